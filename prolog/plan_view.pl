/*  LEAD1 planner: a plan's states as a pose over its start percept.
*/
:- module(plan_view,
          [ view_law/5,                 % +H, +W, +N, +Groups, -Law
            view_context/5,             % +H, +W, +Start, +Laws, -Ctx
            view_start/2,               % +Ctx, -State
            view_step/4,                % +Ctx, +State, +Action, -Next
            view_value/4,               % +Ctx, +State, +Cell, -Label
            view_cell_of/4,             % +Ctx, +State, +Label, -Cell
            view_has_unknown/2,         % +Ctx, +State
            view_percept/3,             % +Ctx, +State, -PerceptCompound
            percept_view_state/4,       % +Ctx, +Pose, +PerceptCompound, -State
            view_walk/4                 % +Ctx, +State, +Actions, -Percepts
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(assoc)).
:- use_module(library(yall)).

/** <module> View states: a pose over the start percept and the cells that differ

Option states(view) of plan:plan/5 (our extension). In an egocentric view a step shifts
every cell and a turn rotates them all: the whole percept p(V1, ..., VN) of the whole
states (plan.pl) costs N per successor (built, hashed, scanned by the goal test) where
the laws compute a few cells specially and copy the rest from their neighbours. A view
state is instead

    vs(R, OY, OX, Overrides, Attributes)

read against the plan's start percept: the state's cell at centred position (Y, X) (the
agent's cell (0, 0)) is the start percept's cell at world position rot_R(Y, X) + (OY, OX)
(the start percept's centred positions are the world's; a position beyond the start view
is `outside`), unless Overrides (an ordered list of Key-Label, Key an integer for a world
position) gives it another label; Attributes is a(V1, ..., VK), the percept's attribute
values. It is canonical: Overrides holds only the positions the state shows and only
labels other than that default, so two view states are equal iff they have the same pose
and show the same percept.

A law moves the pose: an action's compiled trees (plan.pl gives them grouped by the cells
their tests read, with one leaf label per member and leaf) are read here once per set of
trees (view_law/5): the action's candidate moves (the up to three transforms, a rotation
of the view about the agent's cell and an offset, that the most copy leaves of all its
groups follow: a step is an offset of one, a turn a rotation, a blocked move none), and
for every group, leaf and candidate the members the candidate gives and the others. A
successor walks each group's tests once on the state, takes the candidate that gives the
most cells over the leaves reached as the new pose, and computes only the cells it does
not give (the agent's and the sampled cells with their own trees, the attributes, a
group whose leaf moves otherwise), as overrides; the cells a step brings into view as
`outside` cost nothing where the new pose shows them beyond the start view (their
default there). So a successor costs the cells the laws compute specially, not N, and
predicts exactly what the compiled clause does (tests/test_planner.py compares the two,
and tree:predict_percept/4).

What it costs: each cell computed specially costs some microseconds of Prolog, where the
compiled clause builds a whole percept in one unification; a young model whose laws are
split among many groups, or that leaves many cells unknown (each an override), computes
most cells specially, and its view states cost more than whole ones (docs/minigrid.md,
measured).

What it assumes, checked by plan.pl before it uses view states: an odd H x W egocentric
view that does not wrap, whose agent is its centre cell (no `agent` label). Where two
poses show the same percept (a world that looks the same from two places, or a young
model whose predictions move the room in a way its laws' moves do not: then the room is
carried by overrides at one pose and shown by the start at another; seen on DoorKey-5x5)
the two view states are two states, where the whole states are one: a search then meets
more states and may stop at its node cap elsewhere; what its states predict is the same.
*/

                 /*******************************
                 *             LAWS             *
                 *******************************/

%!  view_law(+H, +W, +N, +Groups, -Law) is det.
%
%   Groups: Skel-Members pairs as plan.pl compiles them (Skel the tests' skeleton, its
%   leaves numbered 0.., or leaf(0) for cells whose tree is a leaf; Members Cell-Leaves,
%   Leaves their leaf labels class(L) or copy(J) in the skeleton's order), over all
%   cells 1..N of the percept (grid cells 1..H*W, then attributes). Law is
%   law(Transforms, Gs): Transforms t(D1, ..., Dk), the action's candidate moves (the k
%   =< 3 transforms d(R, DY, DX) that the most copy leaves of all its groups and leaves
%   follow; d(0, 0, 0) where none does), Gs a list of g(Skel, LeafPlans, NonePlan),
%   LeafPlans lps(...) a plan per leaf (arg I+1 for leaf I), NonePlan the plan where
%   the tests reach no branch (every member unknown); a plan is lp(Covered, Explicit),
%   Covered c(C1, ..., Ck) the members transform Di gives, Explicit e(E1, ..., Ek) the
%   others as Cell-Leaf.
view_law(H, W, _N, Groups, law(TT, Gs)) :-
    findall(D, ( member(_-Members, Groups),
                 Members = [_-Leaves0|_], nth0(I, Leaves0, _),
                 member(C-Ls, Members), nth0(I, Ls, copy(J)),
                 copy_vote(H, W, C, J, D) ),
            Votes),
    (   Votes == []
    ->  Ts = [d(0, 0, 0)]
    ;   msort(Votes, Sorted),
        clumped_pairs(Sorted, Counts),
        map_list_to_pairs([_-C, K]>>(K is -C), Counts, Keyed),
        keysort(Keyed, ByCount),            % most votes first, standard order among equals
        pairs_values(ByCount, Ranked),
        pairs_keys(Ranked, Ds),
        length(Ds, ND), K is min(3, ND),
        length(Ts, K), append(Ts, _, Ds)
    ),
    TT =.. [t|Ts],
    maplist(group_law(H, W, Ts), Groups, Gs).

%   copy_vote(+H, +W, +Cell, +J, -D) is nondet: the transforms under which grid Cell
%   copying grid cell J is the move (one per rotation)
copy_vote(H, W, C, J, d(R, DY, DX)) :-
    HW is H * W,
    C =< HW, J =< HW,
    cell_pos(W, H, C, Y, X), cell_pos(W, H, J, YJ, XJ),
    between(0, 3, R),
    rot(R, Y, X, Y1, X1),
    DY is YJ - Y1, DX is XJ - X1.

group_law(H, W, Ts, Skel-Members, g(Skel, LeafPlans, NonePlan)) :-
    Members = [_-Leaves0|_],
    length(Leaves0, NLeaves),
    NL1 is NLeaves - 1,
    numlist(0, NL1, Is),
    maplist(leaf_plan(H, W, Ts, Members), Is, Plans),
    LeafPlans =.. [lps|Plans],
    findall(C-class(unknown), member(C-_, Members), Unknown),
    length(Ts, K),
    length(Zeros, K), maplist(=(0), Zeros), CT =.. [c|Zeros],
    length(Us, K), maplist(=(x(Unknown, none)), Us), ET =.. [e|Us],
    NonePlan = lp(CT, ET).

leaf_plan(H, W, Ts, Members, I, lp(CT, ET)) :-
    findall(C-L, ( member(C-Ls, Members), nth0(I, Ls, L) ), All),
    maplist(transform_plan(H, W, All), Ts, Cs, Es),
    CT =.. [c|Cs],
    ET =.. [e|Es].

%   transform_plan(+H, +W, +All, +D, -Covered, -Explicit): Explicit is x(Cells, Enter):
%   Cells the members D does not give, but those that D brings into view from beyond
%   it and that become `outside`, which are Enter = enter(Box, Cells) (Box their
%   bounding box in the view's centred positions, box(Y0, X0, Y1, X1)) or none: where
%   their positions are beyond the start view too, their label is what the start view
%   gives them there, and they cost nothing
transform_plan(H, W, All, D, Covered, x(Cells, Enter)) :-
    partition(covered(H, W, D), All, Cov, Explicit),
    length(Cov, Covered),
    partition(entering_outside(H, W, D), Explicit, Entering, Cells),
    (   Entering == []
    ->  Enter = none
    ;   findall(Y-X, ( member(C-_, Entering), cell_pos(W, H, C, Y, X) ), YXs),
        pairs_keys_values(YXs, Ys, Xs),
        min_list(Ys, Y0), max_list(Ys, Y1), min_list(Xs, X0), max_list(Xs, X1),
        Enter = enter(box(Y0, X0, Y1, X1), Entering)
    ).

entering_outside(H, W, d(R, DY, DX), C-class(outside)) :-
    C =< H * W,
    cell_pos(W, H, C, Y, X),
    rot(R, Y, X, Y1, X1),
    YJ is Y1 + DY, XJ is X1 + DX,
    \+ pos_cell(H, W, YJ, XJ, _).

clumped_pairs(Sorted, Counts) :-
    maplist([X, X-1]>>true, Sorted, Ones),
    clump(Ones, Counts).

clump([], []).
clump([X-N0|T], Out) :-
    (   T = [X-N1|T1]
    ->  N is N0 + N1, clump([X-N|T1], Out)
    ;   Out = [X-N0|Out1], clump(T, Out1)
    ).

covered(H, W, d(R, DY, DX), C-copy(J)) :-
    HW is H * W,
    C =< HW, J =< HW,
    cell_pos(W, H, C, Y, X),
    rot(R, Y, X, Y1, X1),
    YJ is Y1 + DY, XJ is X1 + DX,
    pos_cell(H, W, YJ, XJ, J).

%   cell_pos(+W, +H, +Cell, -Y, -X): grid cell Cell (1-based) at centred position (Y, X)
cell_pos(W, H, C, Y, X) :-
    Y is (C - 1) // W - H // 2,
    X is (C - 1) mod W - W // 2.

cell_pos_pair(W, H, C, Y-X) :-
    cell_pos(W, H, C, Y, X).

%   pos_cell(+H, +W, +Y, +X, -Cell) is semidet: the grid cell at centred (Y, X), if any
pos_cell(H, W, Y, X, C) :-
    R is Y + H // 2, Col is X + W // 2,
    R >= 0, R < H, Col >= 0, Col < W,
    C is R * W + Col + 1.

%   rot(+R, +Y, +X, -Y1, -X1): (Y, X) rotated R quarter turns; rot(A) after rot(B) is
%   rot(A + B)
rot(0, Y, X, Y, X).
rot(1, Y, X, X, Y1) :- Y1 is -Y.
rot(2, Y, X, Y1, X1) :- Y1 is -Y, X1 is -X.
rot(3, Y, X, X1, Y) :- X1 is -X.

                 /*******************************
                 *            STATES            *
                 *******************************/

%!  view_context(+H, +W, +Start:list, +Laws, -Ctx) is det.
%
%   The plan's context: Start (the start percept, H*W grid cells then the attributes),
%   Laws (Action-Law pairs, view_law/5), the positions of every cell, and the start's
%   cells by label (so that the goal test and the distance bound find a label's cells
%   without a scan of the view).
view_context(H, W, Start, Laws, Ctx) :-
    StartT =.. [p|Start],
    HW is H * W,
    length(Start, N),
    K is N - HW,
    numlist(1, HW, Cells),
    maplist(cell_pos_pair(W, H), Cells, Poss),
    PosT =.. [pos|Poss],
    findall(L-Key, ( nth1(C, Start, L), C =< HW, arg(C, PosT, Y-X), key(Y, X, Key) ),
            LKs),
    msort(LKs, Sorted),
    group_pairs_by_key(Sorted, ByLabel),
    list_to_assoc(ByLabel, Index),
    HH is H // 2, WW is W // 2,
    Ctx = view(H, W, HW, HH, WW, K, StartT, PosT, Index, Laws).

%!  view_start(+Ctx, -State) is det.
view_start(view(_, _, HW, _, _, K, StartT, _, _, _), vs(0, 0, 0, [], Attrs)) :-
    attributes(StartT, HW, K, Attrs).

%   attributes(+P, +HW, +K, -Attrs): a(V1, ..., VK), the K values of P after its grid
attributes(P, HW, K, Attrs) :-
    findall(V, ( between(1, K, I), J is HW + I, arg(J, P, V) ), Vs),
    Attrs =.. [a|Vs].

%   key(+Y, +X, -Key): a world position as one integer (|X| < 2048)
key(Y, X, K) :- K is Y * 4096 + X.

key_pos(K, Y, X) :-
    X is ((K + 2048) mod 4096) - 2048,
    Y is (K - X) // 4096.

%   start_value(+Ctx, +Y, +X, -L): the start percept's label at world (Y, X)
start_value(view(H, W, _, HH, WW, _, StartT, _, _, _), Y, X, L) :-
    R is Y + HH, C is X + WW,
    (   R >= 0, R < H, C >= 0, C < W
    ->  I is R * W + C + 1,
        arg(I, StartT, L)
    ;   L = outside
    ).

%   world(+Ctx, +R, +OY, +OX, +Cell, -Key): the world position of grid Cell under a pose
world(view(_, _, _, _, _, _, _, PosT, _, _), R, OY, OX, C, Y, X) :-
    arg(C, PosT, Y0-X0),
    rot(R, Y0, X0, Y1, X1),
    Y is Y1 + OY, X is X1 + OX.

%   shown(+Ctx, +R, +OY, +OX, +Y, +X, -Cell) is semidet: the grid cell showing world
%   (Y, X) under a pose, if the view shows it
shown(view(H, W, _, _, _, _, _, _, _, _), R, OY, OX, Y, X, C) :-
    RI is (4 - R) mod 4,
    Y0 is Y - OY, X0 is X - OX,
    rot(RI, Y0, X0, Y1, X1),
    pos_cell(H, W, Y1, X1, C).

%!  view_value(+Ctx, +State, +Cell, -Label) is det.
%
%   Cell's label in State (grid cells, then attributes).
view_value(Ctx, vs(R, OY, OX, Ov, Attrs), I, V) :-
    Ctx = view(_, _, HW, _, _, _, _, _, _, _),
    (   I > HW
    ->  J is I - HW, arg(J, Attrs, V)
    ;   world(Ctx, R, OY, OX, I, Y, X),
        key(Y, X, Key),
        (   memberchk(Key-V0, Ov)
        ->  V = V0
        ;   start_value(Ctx, Y, X, V)
        )
    ).

%!  view_cell_of(+Ctx, +State, +Label, -Cell) is nondet.
%
%   Cell is a grid cell of State holding Label: the start's cells of that label still
%   shown and not overridden, then the overrides of that label (for `outside`, which
%   the start does not index beyond its view, every cell is read).
view_cell_of(Ctx, S, outside, I) :- !,
    Ctx = view(_, _, HW, _, _, _, _, _, _, _),
    between(1, HW, I),
    view_value(Ctx, S, I, outside).
view_cell_of(Ctx, vs(R, OY, OX, Ov, _), L, I) :-
    Ctx = view(_, _, _, _, _, _, _, _, Index, _),
    (   get_assoc(L, Index, Keys),
        member(Key, Keys),
        \+ memberchk(Key-_, Ov)
    ;   member(Key-L, Ov)
    ),
    key_pos(Key, Y, X),
    shown(Ctx, R, OY, OX, Y, X, I).

%!  view_has_unknown(+Ctx, +State) is semidet.
view_has_unknown(Ctx, S) :-
    S = vs(_, _, _, Ov, Attrs),
    (   memberchk(_-unknown, Ov)
    ->  true
    ;   arg(_, Attrs, unknown)
    ->  true
    ;   view_cell_of(Ctx, S, unknown, _)
    ->  true
    ).

%!  view_percept(+Ctx, +State, -P) is det.
%
%   State as the whole percept compound p(V1, ..., VN).
view_percept(Ctx, S, P) :-
    Ctx = view(_, _, HW, _, _, K, _, _, _, _),
    N is HW + K,
    findall(V, ( between(1, N, I), view_value(Ctx, S, I, V) ), Vs),
    P =.. [p|Vs].

%!  percept_view_state(+Ctx, +Pose, +P, -State) is det.
%
%   The view state of pose Pose (R-OY-OX) showing the whole percept P.
percept_view_state(Ctx, R-OY-OX, P, vs(R, OY, OX, Ov, Attrs)) :-
    Ctx = view(_, _, HW, _, _, K, _, _, _, _),
    findall(Key-V, ( between(1, HW, I), arg(I, P, V),
                     world(Ctx, R, OY, OX, I, Y, X),
                     start_value(Ctx, Y, X, D), V \== D,
                     key(Y, X, Key) ),
            Ov0),
    msort(Ov0, Ov),
    attributes(P, HW, K, Attrs).

%!  view_walk(+Ctx, +State, +Actions:list, -Percepts:list) is semidet.
%
%   The states along Actions from State by view_step/4, each read back as a percept list
%   (for tests: what the laws make of a path).
view_walk(_, _, [], []).
view_walk(Ctx, S0, [A|As], [P|Ps]) :-
    view_step(Ctx, S0, A, S),
    view_percept(Ctx, S, PT),
    PT =.. [_|P],
    view_walk(Ctx, S, As, Ps).

                 /*******************************
                 *          SUCCESSORS          *
                 *******************************/

%!  view_step(+Ctx, +State, +Action, -Next) is semidet.
%
%   Next is State's successor under Action by the compiled laws; fails for an action
%   without a law (plan.pl then predicts the whole percept).
view_step(Ctx, S, A, S1) :-
    Ctx = view(_, _, _, _, _, _, _, _, _, Laws),
    memberchk(A-law(TT, Gs), Laws),
    maplist(reached(Ctx, S), Gs, Plans),
    functor(TT, t, K),
    main_transform(K, Plans, 0, 0, I),
    arg(I, TT, D),
    S = vs(R, OY, OX, Ov0, Attrs0),
    pose_after(R, OY, OX, D, R1, OY1, OX1),
    foldl(explicit_cells(Ctx, R1, OY1, OX1, I), Plans, [], Cells),
    maplist(cell_value(Ctx, S), Cells, Values),
    functor(Attrs0, a, NA),
    functor(Attrs, a, NA),
    writes(Values, Ctx, R1, OY1, OX1, Attrs, Ws0),
    msort(Ws0, Ws),
    merge_overrides(Ov0, Ws, Ov1),
    (   D == d(0, 0, 0)
    ->  Ov = Ov1                            % the same pose shows the same positions
    ;   include(shown_override(Ctx, R1, OY1, OX1), Ov1, Ov)
    ),
    S1 = vs(R1, OY1, OX1, Ov, Attrs).

%   reached(+Ctx, +State, +Group, -Plan): the leaf plan the group's tests reach
reached(Ctx, S, g(Skel, LeafPlans, NonePlan), Plan) :-
    walk(Skel, Ctx, S, I),
    (   I == none -> Plan = NonePlan ; I1 is I + 1, arg(I1, LeafPlans, Plan) ).

walk(leaf(I), _, _, I).
walk(split(cell(J), Bs, O), Ctx, S, I) :-
    view_value(Ctx, S, J, X),
    (   memberchk(X-Sub, Bs)
    ->  walk(Sub, Ctx, S, I)
    ;   O == none
    ->  I = none
    ;   walk(O, Ctx, S, I)
    ).

%   main_transform(+K, +Plans, +Best0, +I0, -I): the candidate move (1..K) that covers
%   the most cells over the plans the groups reached (the first among equals)
main_transform(K, Plans, Best0, I0, I) :-
    (   K =:= 0
    ->  ( I0 =:= 0 -> I = 1 ; I = I0 )
    ;   foldl(covered_by(K), Plans, 0, Sum),
        (   Sum >= Best0, Sum > 0 -> Best = Sum, I1 = K ; Best = Best0, I1 = I0 ),
        K1 is K - 1,
        main_transform(K1, Plans, Best, I1, I)
    ).

covered_by(K, lp(CT, _), S0, S) :-
    arg(K, CT, C),
    S is S0 + C.

%   explicit_cells(+Ctx, +Pose..., +I, +Plan, +Cells0, -Cells): the cells of Plan that
%   move I does not give (those it brings into view as `outside` only where the new
%   pose shows them inside the start view)
explicit_cells(Ctx, R, OY, OX, I, lp(_, ET), Cs0, Cs) :-
    arg(I, ET, x(Explicit, Enter)),
    append(Explicit, Cs0, Cs1),
    (   Enter = enter(Box, Entering),
        \+ box_beyond_start(Ctx, R, OY, OX, Box)
    ->  append(Entering, Cs1, Cs)
    ;   Cs = Cs1
    ).

%   box_beyond_start(+Ctx, +R, +OY, +OX, +Box) is semidet: the world positions of the
%   view's box Box under the pose are all beyond the start view (a quarter turn maps a
%   box onto a box: its corners suffice)
box_beyond_start(view(_, _, _, HH, WW, _, _, _, _, _), R, OY, OX, box(Y0, X0, Y1, X1)) :-
    rot(R, Y0, X0, A0, B0), rot(R, Y1, X1, A1, B1),
    WY0 is min(A0, A1) + OY, WY1 is max(A0, A1) + OY,
    WX0 is min(B0, B1) + OX, WX1 is max(B0, B1) + OX,
    (   WY1 < -HH -> true
    ;   WY0 > HH -> true
    ;   WX1 < -WW -> true
    ;   WX0 > WW
    ).

cell_value(Ctx, S, C-Leaf, C-V) :-
    leaf_value(Leaf, Ctx, S, V).

leaf_value(class(L), _, _, L).
leaf_value(copy(J), Ctx, S, V) :-
    view_value(Ctx, S, J, V).

%   pose_after(+R, +OY, +OX, +D, -R1, -OY1, -OX1): the pose after a move by D (a state
%   cell at p showing what the parent showed at rot_DR(p) + (DY, DX))
pose_after(R, OY, OX, d(DR, DY, DX), R1, OY1, OX1) :-
    R1 is (R + DR) mod 4,
    rot(R, DY, DX, Y1, X1),
    OY1 is OY + Y1, OX1 is OX + X1.

%   writes(+CellValues, +Ctx, +Pose..., +Attrs, -Writes): grid cells as Key-Label
%   overrides (Key-'$default' where the label is the default), attributes set in Attrs
writes([], _, _, _, _, _, []).
writes([C-V|CVs], Ctx, R, OY, OX, Attrs, Ws) :-
    Ctx = view(_, _, HW, _, _, _, _, _, _, _),
    (   C > HW
    ->  J is C - HW, arg(J, Attrs, V), Ws = Ws1
    ;   world(Ctx, R, OY, OX, C, Y, X),
        key(Y, X, Key),
        start_value(Ctx, Y, X, Def),
        (   V == Def -> Ws = [Key-'$default'|Ws1] ; Ws = [Key-V|Ws1] )
    ),
    writes(CVs, Ctx, R, OY, OX, Attrs, Ws1).

%   merge_overrides(+Old, +Writes, -New): both ordered by key; a write wins, and a
%   write of the default removes the key
merge_overrides([], Ws, New) :- !,
    exclude([_-'$default']>>true, Ws, New).
merge_overrides(Old, [], Old) :- !.
merge_overrides([K1-V1|Os], [K2-V2|Ws], New) :-
    compare(O, K1, K2),
    (   O == (<)
    ->  New = [K1-V1|New1], merge_overrides(Os, [K2-V2|Ws], New1)
    ;   O == (>)
    ->  (   V2 == '$default' -> New = New1 ; New = [K2-V2|New1] ),
        merge_overrides([K1-V1|Os], Ws, New1)
    ;   (   V2 == '$default' -> New = New1 ; New = [K2-V2|New1] ),
        merge_overrides(Os, Ws, New1)
    ).

shown_override(Ctx, R, OY, OX, Key-_) :-
    key_pos(Key, Y, X),
    shown(Ctx, R, OY, OX, Y, X, _).
