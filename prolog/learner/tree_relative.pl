/*  LEAD1 world-model learner: laws relative to the agent and the cell, across view sizes.
*/
:- module(tree_relative,
          [ relative_tree/5,            % +Tree, +Cell, +Shape, +Wraps, -Rel
            relative_tree/6,            % +Tree, +Cell, +Shape, +Wraps, +Tests, -Rel
            relative_law/5,             % +Pairs, +Shape, +Wraps, -Law, -Shared
            law_trees/5,                % +Law, +Shape, +Wraps, +Beyond, -Pairs
            law_cells/6,                % +Model, +Law, +Shape, +Wraps, +Cells, -Pairs
            action_laws/4,              % +Pairs, +Shape, +Wraps, -ActionLaws
            action_law_cells/6,         % +Model, +ActionLaws, +Shape, +Wraps, +Cells, -Pairs
            action_law_branches/6,      % +Model, +ActionLaws, +Shape, +Wraps, +Cells, -Pairs
            transfer_trees/6            % +Pairs, +FromShape, +Wraps, +NAttrs, +ToShape, -ToPairs
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(error)).
:- use_module(library(aggregate)).
:- use_module(library(occurs)).
:- use_module(library(yall)).
:- use_module(library(assoc)).
:- use_module('../experience').

/** <module> A model's law, stated relative to the agent and the cell, in any view size

A tree names absolute cells of one view shape (H, W), the agent's cell at (H//2, W//2);
cells H*W+1, ... are the percept's attributes (such as `carrying`). Read relative to the
agent and the cell, many cells' trees are one law (what `lead1 rules show` states
once). In the relative form (relative_tree/5):

    a(DR, DC)   a test on the grid cell at offset (DR, DC) from the agent's cell, or a
                leaf of an attribute's tree copying that cell
    x(K)        a test on, or a copy of, attribute K (cell H*W+K)
    c(DR, DC)   a leaf: the label of the cell at offset (DR, DC) from the target cell
                (on a wrapping view the shortest offset): a translation
    r(K)        a leaf: the label of the cell at the target cell's position rotated K
                quarter turns about the agent's cell, a quarter turn taking offset
                (DR, DC) to (-DC, DR) (in an egocentric view a turn rotates the view:
                after turning left, the cell at offset (DR, DC) shows what was at
                (-DC, DR))

and class leaves and the action stay as they are. A copy has one reading where several
fit: an attribute's copy is x(K); a grid cell's copy of its own position rotated (not the
agent's cell, which every rotation keeps) is r(K) in a square view that does not wrap;
every other copy is c(DR, DC). A translation never coincides with a rotation for a one-
cell step, so this chooses between readings only for far copies.

relative_law/5 finds the law most cells of a model share; law_cells/6 states it for
other cells of the same view and keeps it where it holds on every stored instance (the
learner's search `relative`, tree.pl); law_trees/5 and transfer_trees/6 state a model's
laws for a view of another size. Where the law reads a cell beyond a view that does not
wrap, the cell's leaf is a class: induced from the data by law_cells/6 (in an
egocentric view of a whole world, what lies beyond the view is always `outside`), or the
one its model's cells show (transfer_trees/6).

An update states an action's laws for most of the view's cells whenever they change
(action_law_cells/6, action_law_branches/6). Which cells a reading of a law holds for is
kept per model (LAW MEMO below) and brought up to date with the instances stored since it
was last asked, and a law's tree is stated only for the cells that take it.
*/

%!  relative_tree(+Tree, +Cell, +Shape, +Wraps, -Rel) is det.
%
%   Rel is Tree, the tree of Cell in a view of Shape = H-W, in the relative form.
relative_tree(T0, C, Shape, Wraps, T) :-
    map_tree(rel_attr(Shape), rel_leaf(C, Shape, Wraps), T0, T).

%!  relative_tree(+Tree, +Cell, +Shape, +Wraps, +Tests, -Rel) is det.
%
%   As relative_tree/5 with Tests = `agent`; with Tests = `cell` a test on a grid cell
%   is read as a copy of it is (relative to Cell: c(DR, DC) or r(K)), the reading under
%   which the tests of cells that look at their own neighbours are one law (the paper's
%   torus worlds; what `lead1 rules show` groups by, tree_laws.pl). Tree may be `none`
%   or hold `none` subtrees (a tree restricted to an action).
relative_tree(T0, C, Shape, Wraps, agent, T) =>
    map_tree(rel_attr(Shape), rel_leaf(C, Shape, Wraps), T0, T).
relative_tree(T0, C, Shape, Wraps, cell, T) =>
    map_tree(rel_test(C, Shape, Wraps), rel_leaf(C, Shape, Wraps), T0, T).

rel_test(C, Shape, Wraps, cell(J), A) :- !,
    rel_leaf(C, Shape, Wraps, copy(J), A).
rel_test(_, _, _, A, A).

%!  map_tree(:OnAttr, :OnLeaf, +Tree0, -Tree) is semidet.
%
%   Tree is Tree0 with call(OnAttr, A0, A) on every split's attribute and
%   call(OnLeaf, L0, L) on every leaf's label; fails where one of them fails. The one
%   walk over a tree's form that the translations of this module share.
map_tree(_, _, none, none).
map_tree(_, OnLeaf, leaf(L0), leaf(L)) :-
    call(OnLeaf, L0, L).
map_tree(OnAttr, OnLeaf, split(A0, Bs0, O0), split(A, Bs, O)) :-
    call(OnAttr, A0, A),
    maplist(map_branch(OnAttr, OnLeaf), Bs0, Bs),
    (   O0 == none -> O = none ; map_tree(OnAttr, OnLeaf, O0, O) ).

map_branch(OnAttr, OnLeaf, V-S0, V-S) :-
    map_tree(OnAttr, OnLeaf, S0, S).

rel_attr(H-W, cell(J), A) :- !,
    (   J > H * W
    ->  K is J - H * W, A = x(K)
    ;   agent_offset(J, H-W, DR-DC), A = a(DR, DC)
    ).
rel_attr(_, A, A).

rel_leaf(_, _, _, class(K), class(K)).
rel_leaf(C, H-W, Wraps, copy(J), L) :-
    G is H * W,
    (   J > G
    ->  K is J - G, L = x(K)
    ;   C > G
    ->  agent_offset(J, H-W, DR-DC), L = a(DR, DC)
    ;   agent_offset(C, H-W, O),
        agent_offset(J, H-W, OJ),
        (   Wraps \== true, H =:= W, O \== 0-0,
            between(1, 3, K), rot(K, O, OJ)
        ->  L = r(K)
        ;   pos(J, W, RJ, KJ), pos(C, W, RC, KC),
            DR0 is RJ - RC, DC0 is KJ - KC,
            (   Wraps == true
            ->  shortest(DR0, H, DR), shortest(DC0, W, DC)
            ;   DR = DR0, DC = DC0
            ),
            L = c(DR, DC)
        )
    ).

%   rot(+K, +Offset, -Rotated): K quarter turns, each (DR, DC) -> (-DC, DR)
rot(K, DR-DC, O) :-
    (   K =:= 0
    ->  O = DR-DC
    ;   NDC is -DC,
        K1 is K - 1,
        rot(K1, NDC-DR, O)
    ).

shortest(D0, N, D) :-
    D1 is D0 mod N,
    ( D1 > N // 2 -> D is D1 - N ; D = D1 ).

agent_offset(J, H-W, DR-DC) :-
    pos(J, W, R, K),
    DR is R - H // 2, DC is K - W // 2.

pos(J, W, R, K) :- R is (J - 1) // W, K is (J - 1) mod W.

%!  relative_law(+Pairs, +Shape, +Wraps, -Law, -Shared) is semidet.
%
%   Law is the relative form shared by the most grid cells' trees of the Cell-Tree Pairs
%   of a model of view Shape = H-W (Wraps true for a torus view); Shared the cells that
%   have it (ties: the law of the lowest cell). Fails for no grid cell's tree.
relative_law(Pairs, H-W, Wraps, Law, Shared) :-
    G is H * W,
    findall(L-C, ( member(C-T, Pairs), C =< G, relative_tree(T, C, H-W, Wraps, L) ),
            LCs),
    LCs \== [],
    msort(LCs, Sorted),
    group_pairs_by_key(Sorted, Groups),
    foldl(largest, Groups, none, Law-Shared).

largest(L-Cs, none, L-Cs) :- !.
largest(L-Cs, L0-Cs0, Best) :-
    length(Cs, N), length(Cs0, N0),
    Cs = [C|_], Cs0 = [C0|_],
    (   ( N > N0 ; N =:= N0, C < C0 ) -> Best = L-Cs ; Best = L0-Cs0 ).

%!  law_trees(+Law, +Shape, +Wraps, +Beyond, -Pairs) is det.
%
%   The Cell-Tree pairs of Law stated for every grid cell of a view of Shape = H-W. Where
%   the law reads a cell beyond a view that does not wrap, the leaf is class(Beyond);
%   Beyond `none`: such a cell has no pair.
law_trees(Law, H-W, Wraps, Beyond, Pairs) :-
    N is H * W,
    findall(C-T, ( between(1, N, C), absolute(Law, C, H-W, Wraps, Beyond, T) ), Pairs).

absolute(T0, C, Shape, Wraps, Beyond, T) :-
    map_tree(abs_attr(Shape), abs_leaf(C, Shape, Wraps, Beyond), T0, T).

abs_attr(H-W, a(DR, DC), cell(J)) :- !,
    agent_cell(DR-DC, H-W, J).
abs_attr(H-W, x(K), cell(J)) :- !,
    J is H * W + K.
abs_attr(_, A, A).

agent_cell(DR-DC, H-W, J) :-
    R is H // 2 + DR, K is W // 2 + DC,
    in_view(R, K, H-W),
    J is R * W + K + 1.

abs_leaf(_, _, _, _, class(K), class(K)).
abs_leaf(_, H-W, _, _, x(K), copy(J)) :-
    J is H * W + K.
abs_leaf(_, Shape, _, Beyond, a(DR, DC), L) :-
    (   agent_cell(DR-DC, Shape, J) -> L = copy(J) ; beyond(Beyond, L) ).
abs_leaf(C, Shape, Wraps, Beyond, c(DR, DC), L) :-
    (   translated(C, DR-DC, Shape, Wraps, J) -> L = copy(J) ; beyond(Beyond, L) ).
abs_leaf(C, Shape, _, Beyond, r(K), L) :-
    (   rotated(C, K, Shape, J) -> L = copy(J) ; beyond(Beyond, L) ).

beyond(Beyond, class(Beyond)) :- Beyond \== none.

%   the cell at offset D from cell C (semidet: fails beyond a view that does not wrap)
translated(C, DR-DC, H-W, Wraps, J) :-
    pos(C, W, RC, KC),
    R0 is RC + DR, K0 is KC + DC,
    (   Wraps == true
    ->  R is R0 mod H, K is K0 mod W
    ;   R = R0, K = K0, in_view(R, K, H-W)
    ),
    J is R * W + K + 1.

%   the cell at C's position rotated K quarter turns about the agent (semidet)
rotated(C, K, Shape, J) :-
    agent_offset(C, Shape, O),
    rot(K, O, OJ),
    agent_cell(OJ, Shape, J).

in_view(R, K, H-W) :- R >= 0, R < H, K >= 0, K < W.

                 /*******************************
                 *   A LAW ON THE STORED DATA   *
                 *******************************/

%!  law_cells(+Model, +Law, +Shape, +Wraps, +Cells, -Pairs) is det.
%
%   Pairs are the Cell-Tree pairs of Law stated for those grid Cells of Model's view
%   (Shape = H-W) where it predicts the next label of every stored instance. Where the
%   law reads beyond the view, the cell's leaf is the class its instances at that leaf
%   show, if they show one. The law's tests are on the action, the attributes and cells
%   at fixed offsets from the agent, so an instance reaches the same leaf for every
%   cell: each instance's leaf is found once, and a cell is checked leaf by leaf
%   (compare its next label with the one its reference held), not by walking a tree
%   per cell and instance.
law_cells(Model, Law, Shape, Wraps, Cells, Pairs) :-
    transition_count(Model, Count),
    law_cells(Model, Law, _, Count, Shape, Wraps, Cells, Pairs).

%   law_cells(+Model, +Law, ?Action, +Count, +Shape, +Wraps, +Cells, -Pairs): law_cells/6
%   on the stored instances of Action (all of them if unbound), Count of them
law_cells(Model, Law, Action, Count, Shape, Wraps, Cells, Pairs) :-
    number_leaves(Law, 0, _, Numbered, Forms),
    (   leaf_groups(Model, Numbered, Action, Count, Shape, Groups)
    ->  findall(C-T,
                ( member(C, Cells),
                  maplist(leaf_holds(C, Shape, Wraps, Groups), Forms, Leaves0),
                  beyond_leaves(Leaves0, Leaves),
                  fill_leaves(Numbered, Shape, Leaves, T) ),
                Pairs)
    ;   Pairs = []                      % the law predicts nothing for some instance
    ).

%   leaf_groups(+Model, +Numbered, ?Action, +Count, +Shape, -Groups) is semidet: the
%   stored instances of Action grouped by the leaf of the Numbered law they reach,
%   I-[P-N, ...]; fails unless all Count of them reach a leaf (the law predicts
%   nothing for some instance)
leaf_groups(Model, Numbered, Action, Count, Shape, Groups) :-
    findall(I-(P-N),
            ( experience_instance(Model, _, P, Action, N),
              law_leaf(Numbered, Shape, P, Action, I) ),
            IPNs),
    length(IPNs, Count),
    keysort(IPNs, Sorted),
    group_pairs_by_key(Sorted, Groups).

%   the law with leaf(I) for its I-th leaf (0-based), Forms the I-Form pairs
number_leaves(leaf(F), I0, I, leaf(I0), [I0-F]) :-
    I is I0 + 1.
number_leaves(split(A, Bs0, O0), I0, I, split(A, Bs, O), Forms) :-
    foldl(number_branch, Bs0, Bs, I0-Forms-F1, I1-F1-F2),
    (   O0 == none
    ->  O = none, I = I1, F2 = []
    ;   number_leaves(O0, I1, I, O, FO), F2 = FO
    ).

number_branch(V-S0, V-S, I0-F0-T0, I-F0-T) :-
    number_leaves(S0, I0, I, S, Fs),
    append(Fs, T, T0).

%   law_leaf(+Numbered, +Shape, +P, +A, -I): the leaf an instance reaches (semidet)
law_leaf(leaf(I), _, _, _, I).
law_leaf(split(Attr, Bs, O), Shape, P, A, I) :-
    (   Attr == action -> X = A
    ;   abs_attr(Shape, Attr, cell(J)), arg(J, P, X)
    ),
    (   memberchk(X-Sub, Bs) -> true ; O \== none, Sub = O ),
    law_leaf(Sub, Shape, P, A, I).

%   leaf_holds(+C, +Shape, +Wraps, +Groups, +I-Form, -I-Leaf) is semidet: the law's
%   leaf I stated for cell C (Leaf) predicts C's next label on every instance reaching
%   it. Where the leaf reads beyond the view, Leaf is the class of C's next label on
%   those instances if they agree; `beyond` if none reaches it (a branch given to
%   values the data never showed: beyond_leaves/2)
leaf_holds(C, Shape, Wraps, Groups, I-Form, I-Leaf) :-
    (   memberchk(I-PNs, Groups) -> true ; PNs = [] ),
    (   abs_leaf(C, Shape, Wraps, none, Form, Leaf0)
    ->  Leaf = Leaf0,
        leaf_agrees(Leaf, C, PNs)
    ;   PNs = [_-N0|_]
    ->  arg(C, N0, K),
        Leaf = class(K),
        leaf_agrees(Leaf, C, PNs)
    ;   Leaf = beyond
    ).

%   a leaf beyond the view no instance reached takes the class the cell's other leaves
%   beyond the view have (they agree); none: the law does not hold for the cell
beyond_leaves(Leaves0, Leaves) :-
    (   memberchk(_-beyond, Leaves0)
    ->  findall(K, ( member(_-class(K), Leaves0) ), Ks0),
        sort(Ks0, [K]),
        maplist(beyond_leaf(K), Leaves0, Leaves)
    ;   Leaves = Leaves0
    ).

beyond_leaf(K, I-beyond, I-class(K)) :- !.
beyond_leaf(_, L, L).

leaf_agrees(class(K), C, PNs) :- class_agrees(PNs, C, K).
leaf_agrees(copy(J), C, PNs) :- copy_agrees(PNs, C, J).

class_agrees([], _, _).
class_agrees([_-N|T], C, K) :-
    arg(C, N, V), V == K,
    class_agrees(T, C, K).

copy_agrees([], _, _).
copy_agrees([P-N|T], C, J) :-
    arg(C, N, V), arg(J, P, V0), V == V0,
    copy_agrees(T, C, J).

%   the numbered law with its leaves stated for cell C
fill_leaves(Numbered, Shape, Leaves, T) :-
    map_tree(abs_attr(Shape), numbered_leaf(Leaves), Numbered, T).

numbered_leaf(Leaves, I, L) :-
    memberchk(I-L, Leaves).

                 /*******************************
                 *        LAWS PER ACTION       *
                 *******************************/

%!  action_laws(+Pairs, +Shape, +Wraps, -ActionLaws) is det.
%
%   ActionLaws are Action-Laws pairs, one per action that some grid cell's tree of the
%   Cell-Tree Pairs (a model of view Shape) splits on at its root, in standard order of
%   the actions. Laws are the candidate laws of that action: the relative forms
%   (relative_tree/5) of those trees' subtrees for the action (trees without tests on
%   the action), the forms with the same tests merged into one law whose leaves list
%   every reading the trees give there, alts([Form, ...]), the readings of more cells
%   first; laws with more cells first. These are the laws action_law_cells/6 states
%   for other cells: an action's law may be shared more widely than a whole tree's
%   (the agent's own cell turns with no other cell, but moves forward as every cell
%   does), and a leaf's reading more widely than a whole law's (a class that a few
%   instances happened to show, where the law is a copy).
action_laws(Pairs, Shape, Wraps, ActionLaws) :-
    (   nb_current(tree_relative_action_laws, Key-Laws0),
        Key == Pairs/Shape/Wraps
    ->  ActionLaws = Laws0              % an update whose sampled trees did not change
    ;   action_laws_(Pairs, Shape, Wraps, ActionLaws),
        nb_setval(tree_relative_action_laws, (Pairs/Shape/Wraps)-ActionLaws)
    ).

action_laws_(Pairs, H-W, Wraps, ActionLaws) :-
    G is H * W,
    findall(A-(Skel-Leaves),
            ( member(C-T, Pairs), C =< G,
              T = split(action, Bs, none),
              member(A-Sub, Bs),
              \+ sub_term(split(action, _, _), Sub),
              relative_tree(Sub, C, H-W, Wraps, L),
              number_leaves(L, 0, _, Skel, Forms),
              pairs_values(Forms, Leaves) ),
            ASLs0),
    msort(ASLs0, ASLs),
    group_pairs_by_key(ASLs, ByAction),
    maplist(merge_laws, ByAction, ActionLaws).

%   merge_laws(+A-SkelLeaves, -A-Laws): the laws of action A, one per skeleton (the law
%   with its leaves numbered), each leaf's readings those of every law of A with a leaf
%   on the same path of tests (most cells first)
merge_laws(A-SLs, A-Laws) :-
    findall(Path-Form,
            ( member(Skel-Leaves, SLs),
              skel_path(Skel, [], Path, I),
              nth0(I, Leaves, Form) ),
            PathForms0),
    msort(PathForms0, PathForms),
    group_pairs_by_key(PathForms, ByPath),
    pairs_keys(SLs, Skels0),
    msort(Skels0, Skels1),
    clumped(Skels1, SkelCounts),
    findall(NegN-Law,
            ( member(Skel-N, SkelCounts), NegN is -N,
              path_alts(Skel, [], ByPath, Law) ),
            Ranked0),
    keysort(Ranked0, Ranked),
    pairs_values(Ranked, Laws).

%   skel_path(+Skel, +Path0, -Path, -I): leaf I of Skel is reached by the tests Path
%   (Attr=Value from the root, Attr=other for the other branch)
skel_path(leaf(I), P0, P, I) :-
    reverse(P0, P).
skel_path(split(A, Bs, O), P0, P, I) :-
    (   member(V-S, Bs), skel_path(S, [A=V|P0], P, I)
    ;   O \== none, skel_path(O, [A=other|P0], P, I)
    ).

%   the skeleton with each leaf the readings on its path, most cells first
path_alts(leaf(_), P0, ByPath, leaf(alts(Forms))) :-
    reverse(P0, P),
    memberchk(P-Column, ByPath),
    ranked_readings(Column, Forms).
path_alts(split(A, Bs0, O0), P0, ByPath, split(A, Bs, O)) :-
    maplist(path_alts_branch(A, P0, ByPath), Bs0, Bs),
    (   O0 == none -> O = none ; path_alts(O0, [A=other|P0], ByPath, O) ).

path_alts_branch(A, P0, ByPath, V-S0, V-S) :-
    path_alts(S0, [A=V|P0], ByPath, S).

ranked_readings(Column, Forms) :-
    msort(Column, Sorted),
    clumped(Sorted, Clumps),
    findall(NegN-F, ( member(F-N, Clumps), NegN is -N ), Ranked0),
    keysort(Ranked0, Ranked),
    pairs_values(Ranked, Forms).

%!  action_law_cells(+Model, +ActionLaws, +Shape, +Wraps, +Cells, -Pairs) is det.
%
%   Pairs are the Cell-Tree pairs of those grid Cells of Model's view for which every
%   action of ActionLaws with stored instances has a law (with, at each leaf, one of its
%   readings) that predicts the cell's next label on every stored instance of that
%   action: the tree split(action, [A-Tree_A, ...], none), Tree_A that law stated for
%   the cell. Where several laws or readings hold for a cell, it takes the one that
%   holds for the most of Cells (ties: the order of ActionLaws): where the data leave
%   several consistent with some cells (a step onto the goal, met only in a corner,
%   leaves the far cells as they were either way), the one that also fits the cells
%   that tell them apart is stated. An action with no stored instance is left out of
%   the trees (no prediction).
action_law_cells(_, _, _, _, [], Pairs) :- !,
    Pairs = [].                         % no cell to state them for: nothing to test
action_law_cells(Model, ActionLaws, Shape, Wraps, Cells, Pairs) :-
    action_holding(Model, ActionLaws, Shape, Wraps, Cells, PerAction),
    (   PerAction == []
    ->  Pairs = []
    ;   findall(C-split(action, Bs, none),
                ( member(C, Cells),
                  maplist(action_branch(Shape, Wraps, C), PerAction, Bs) ),
                Pairs)
    ).

%!  action_law_branches(+Model, +ActionLaws, +Shape, +Wraps, +Cells, -Pairs) is det.
%
%   Pairs are Cell-Branches pairs: for each of Cells, the Action-Tree branches of the
%   actions of ActionLaws (with stored instances) that have a law holding for the cell
%   (as action_law_cells/6 picks them), where there is at least one. What an update
%   restates in a cell whose other actions' laws did not change.
action_law_branches(_, _, _, _, [], Pairs) :- !,
    Pairs = [].
action_law_branches(Model, ActionLaws, Shape, Wraps, Cells, Pairs) :-
    action_holding(Model, ActionLaws, Shape, Wraps, Cells, PerAction),
    findall(C-Bs,
            ( member(C, Cells),
              findall(B, ( member(AH, PerAction), action_branch(Shape, Wraps, C, AH, B) ),
                      Bs),
              Bs \== [] ),
            Pairs).

%   action_holding(+Model, +ActionLaws, +Shape, +Wraps, +Cells, -PerAction): per action
%   with stored instances, A-Holding: its laws and the same laws with wider readings
%   (widened_laws/2) that hold for some of Cells, as Law-Tier (alt_law_holding/7, Tier
%   1 for a widened law), the one holding for the most cells first; of two holding for
%   as many, a law with its own readings before a widened one (a widened law that holds
%   where its own does is no better, and may have branches the cell never needs:
%   toggle's split on what the agent carries, stated for a cell that keeps its label
%   under toggle whatever it carries). Cells are distinct grid cells. Which cells a law
%   holds for is a bitset, and a law's tree is stated only for the cells that take it
%   (action_branch/5): most of a view's cells hold for several laws of an action.
action_holding(Model, ActionLaws, Shape, Wraps, Cells, PerAction) :-
    cells_mask(Cells, 0, Want),
    findall(A-Holding,
            ( member(A-Laws, ActionLaws),
              \+ \+ experience_instance(Model, _, _, A, _),
              widened_laws(Laws, Wider),
              findall((NegN-Tier)-(Holds-Tier),
                      ( (   member(Law, Laws), Tier = 0
                        ;   member(Law, Wider), Tier = 1
                        ),
                        alt_law_holding(Model, Law, A, Shape, Wraps, Want, Holds),
                        Holds = law(_, _, Mask),
                        Mask =\= 0,
                        NegN is -popcount(Mask) ),
                      Ranked0),
              keysort(Ranked0, Ranked),
              pairs_values(Ranked, Holding) ),
            PerAction).

%   merged_pair(+C-Tree0, -C-Tree): Tree is a widened law as stated for cell C, Tree0,
%   with every split whose branches all end in the same leaf replaced by that leaf (as
%   toggle's split on what the agent carries, stated for a cell that keeps its label
%   whatever it carries). Such a split says nothing the leaf does not, but leaves the
%   values it never saw unpredicted, where the cell's own search finds the leaf.
merged_pair(C-T0, C-T) :-
    merged(T0, T).

merged(leaf(L), T) => T = leaf(L).
merged(split(A, Bs0, O0), T) =>
    maplist([V-S0, V-S]>>merged(S0, S), Bs0, Bs),
    (   O0 == none -> O = none ; merged(O0, O) ),
    (   Bs = [_-leaf(L)|_],
        forall(member(_-S, Bs), S == leaf(L)),
        ( O == none ; O == leaf(L) )
    ->  T = leaf(L)
    ;   T = split(A, Bs, O)
    ).

%   widened_laws(+Laws, -Wider): the laws of an action whose leaves, after their own
%   readings, take the copies read at any leaf of them (those that add one). A sampled
%   cell reads a leaf as the simplest tree its own data allow: where a rare instance (a
%   step onto the goal) left every sampled cell as it was either way, all of them read
%   that branch "keeps its label" (or a copy that one goal step happened to fit), and
%   the law with the wall test holds only for the cells whose goal steps fit that
%   reading. A simpler candidate without the test ("takes the label of the cell
%   ahead"), which a cell's data refute only where a blocked step changed something
%   there, then held for more cells and was stated for them (1,176 of FourRooms' 1,369
%   after six episodes), or a far cell that held neither was searched alone and got it;
%   and plans walked through walls. Widened, the law with the wall test holds for every
%   cell, and is stated for them.
widened_laws(Laws, Wider) :-
    findall(F, ( member(L, Laws), sub_term(alts(Fs), L), member(F, Fs), F \= class(_) ),
            Copies0),
    sort(Copies0, Copies),
    findall(W, ( member(L, Laws),
                 map_tree(=, widen_leaf(Copies), L, W),
                 W \=@= L ),
            Wider).

widen_leaf(Copies, alts(Fs0), alts(Fs)) :-
    subtract(Copies, Fs0, More),
    append(Fs0, More, Fs).

%   action_branch(+Shape, +Wraps, +C, +A-Holding, -A-Tree) is semidet: the first law of
%   the action (most cells first) that holds for C, stated for C; a widened one (Tier
%   1) with its splits that say nothing merged (merged_pair/2)
action_branch(Shape, Wraps, C, A-Holding, A-T) :-
    member(law(Numbered, Readings, Mask)-Tier, Holding),
    Mask >> C /\ 1 =:= 1, !,
    law_leaves(C, Shape, Wraps, Readings, Leaves),
    fill_leaves(Numbered, Shape, Leaves, T0),
    (   Tier == 0 -> T = T0 ; merged(T0, T) ).

%   alt_law_holding(+Model, +Law, +Action, +Shape, +Wraps, +Want, -Holds): Holds is
%   law(Numbered, Readings, Mask): Law (leaves alts(Forms)) numbered, each leaf's
%   readings ranked (leaf_readings/7) and the bitset Mask of the cells of the bitset Want
%   it holds for, on the stored instances of Action. A cell holds if every leaf has a
%   reading that holds on the instances reaching it; of those, it takes the reading
%   that holds for the most of the cells asked about (ties: the order of Forms). Mask
%   is 0 where the law predicts nothing for some instance. Whether a reading holds for
%   a cell comes from the memo (LAW MEMO below), so an update checks each reading
%   only against the instances stored since it was last asked about.
alt_law_holding(Model, Law, Action, Shape, Wraps, Want, law(Numbered, Readings, Mask)) :-
    number_leaves(Law, 0, _, Numbered, LeafAlts),
    (   memo_groups(Model, Numbered, Action, Shape, Wraps, Key, Groups),
        map_tree(abs_attr(Shape), =, Numbered, _)  % else no cell's tree can be stated
    ->  maplist(leaf_readings(Model-Key, Want, Shape, Wraps, Groups), LeafAlts, Readings),
        foldl(leaf_some_reading, Readings, Want, Some),
        (   memberchk(_-r(none, _), Readings)
        ->  mask_cells(Some, Cands),    % a leaf no instance reaches: beyond_leaves/2 decides
            include([C]>>law_leaves(C, Shape, Wraps, Readings, _), Cands, Held),
            cells_mask(Held, 0, Mask)
        ;   Mask = Some
        )
    ;   Readings = [], Mask = 0
    ).

%   the cells of Mask0 with a reading that holds at the leaf
leaf_some_reading(_-r(_, Ranked), M0, M) :-
    foldl([_-RM, A0, A]>>(A is A0 \/ RM), Ranked, 0, Any),
    M is M0 /\ Any.

%   law_leaves(+C, +Shape, +Wraps, +Readings, -Leaves) is semidet: the law's leaves as
%   stated for cell C (the first reading that holds for it at each leaf, beyond_leaves/2)
law_leaves(C, Shape, Wraps, Readings, Leaves) :-
    maplist(cell_reading(C, Shape, Wraps), Readings, Leaves0),
    beyond_leaves(Leaves0, Leaves).

%   leaf_readings(+Model-Key, +Want, +Shape, +Wraps, +Groups, +I-alts(Forms), -I-r(N0, Ranked)):
%   for leaf I, its readings as Form-Mask pairs (Mask the cells it holds for), most cells
%   of Want first; N0 the next percept of the first instance at the leaf (none: none
%   reaches it)
leaf_readings(MK, Want, Shape, Wraps, Groups, I-alts(Forms0), I-r(N0, Ranked)) :-
    unreached_order(Groups, I, Forms0, Forms),
    (   memberchk(I-Group, Groups) -> true ; Group = g(0, none, []) ),
    Group = g(_, First, _),
    MK = Model-_,
    first_next(Model, First, N0),
    findall(NegN-(F-M),
            ( member(F, Forms),
              reading_mask(MK, I, F, Group, N0, Want, Shape, Wraps, M),
              NegN is -popcount(M /\ Want) ),
            Ranked0),
    keysort(Ranked0, Ranked1),
    pairs_values(Ranked1, Ranked).

%   unreached_order(+Groups, +I, +Forms0, -Forms): a leaf no stored instance reaches
%   takes its copies before its classes. Every reading holds there for every cell, and
%   the first would be stated for all of them: a class one sampled cell's tree gives a
%   value its data never showed (the cell in front under `drop` "becomes key_yellow"
%   where a far cell is a locked door) would be stated for every cell of the view, where
%   the law's copy ("keeps its label") is what the law says of the cells it holds for.
unreached_order(Groups, I, Forms0, Forms) :-
    (   memberchk(I-_, Groups)
    ->  Forms = Forms0
    ;   partition([F]>>(F = class(_)), Forms0, Classes, Copies),
        append(Copies, Classes, Forms)
    ).

cell_reading(C, Shape, Wraps, I-r(N0, Ranked), I-Leaf) :-
    member(F-M, Ranked),
    M >> C /\ 1 =:= 1, !,
    cell_leaf(F, C, Shape, Wraps, N0, Leaf).

                 /*******************************
                 *           LAW MEMO           *
                 *******************************/

%   An update restates the laws of every action whose candidates changed for most of
%   the view's cells, and the candidates change at most steps (a sampled cell's new tree
%   adds or drops a reading), while the stored instances grow by one. Whether a reading
%   holds for a cell depends only on the instances reaching its leaf (the law's tests
%   pick them, whatever the readings) and is a conjunction over them, so it is kept per
%   (action, tests, leaf, reading) and brought up to date with the instances added
%   since; the ranking of readings, which depends on the cells asked about, is not
%   kept. Keyed by the experience's generation (a cleared store forgets it all).
%
%     law_memo_gen(Model, Gen)             the generation the memo is of
%     law_memo_groups(Model, Key, Seen, Groups)
%                                          Key: the action, shape and the law's tests
%                                          (the law numbered, number_leaves/5); Groups
%                                          the instances 1..Seen of the action by leaf,
%                                          I-g(Len, FirstId, IdsNewestFirst) in order of
%                                          I, or `broken` (one reaches no leaf: the law
%                                          predicts nothing for it, now and later)
%     law_memo_holds(Model, Key, I, Form, Len, Judged, Holding)
%                                          of the cells in the bitset Judged, those for
%                                          which reading Form of leaf I holds on the
%                                          first Len instances reaching it (bit C: cell C)

:- dynamic
    law_memo_gen/2,
    law_memo_groups/4,
    law_memo_holds/7.

%   the memo's bound: past this many cells of terms kept (8 bytes each: some 32 MB), a
%   model's memo is forgotten (only time is lost: it is recomputed from the instances).
%   A reading kept is some 25 cells (its bitsets), an instance routed 3 (its id).
law_memo_limit(4000000).

%   memo_groups(+Model, +Numbered, +Action, +Shape, +Wraps, -Key, -Groups) is semidet:
%   leaf_groups/6 from the memo, as I-g(Len, FirstId, Ids) (ids of the instances at leaf
%   I, newest first); fails as leaf_groups/6 does
memo_groups(Model, Numbered, Action, Shape, Wraps, Key, Groups) :-
    experience_state(Model, Gen, Count),
    memo_generation(Model, Gen),
    variant_sha1(k(Action, Shape, Wraps, Numbered), Key),
    (   law_memo_groups(Model, Key, Seen, Groups0) -> true ; Seen = 0, Groups0 = [] ),
    (   Seen =:= Count
    ->  Groups = Groups0
    ;   Groups0 == broken
    ->  Groups = broken
    ;   From is Seen + 1,
        route_ids(From, Count, Model, Numbered, Action, Shape, Groups0, Groups),
        retractall(law_memo_groups(Model, Key, _, _)),
        assertz(law_memo_groups(Model, Key, Count, Groups)),
        Routed is 3 * (Count - Seen),
        law_memo_bound(Model, Routed)
    ),
    Groups \== broken.

memo_generation(Model, Gen) :-
    (   law_memo_gen(Model, Gen)
    ->  true
    ;   forget_law_memo(Model),
        assertz(law_memo_gen(Model, Gen))
    ).

forget_law_memo(Model) :-
    flag(law_memo_size(Model), _, 0),
    retractall(law_memo_gen(Model, _)),
    retractall(law_memo_groups(Model, _, _, _)),
    retractall(law_memo_holds(Model, _, _, _, _, _, _)).

%   route_ids(+Id, +Count, +Model, +Numbered, +Action, +Shape, +Groups0, -Groups): the
%   instances Id..Count of Action added to the leaves they reach
route_ids(Id, Count, Model, Numbered, Action, Shape, G0, G) :-
    (   Id > Count
    ->  G = G0
    ;   experience_instance(Model, Id, P, Action, _)
    ->  (   law_leaf(Numbered, Shape, P, Action, I)
        ->  add_to_leaf(G0, I, Id, G1),
            Id1 is Id + 1,
            route_ids(Id1, Count, Model, Numbered, Action, Shape, G1, G)
        ;   G = broken
        )
    ;   Id1 is Id + 1,
        route_ids(Id1, Count, Model, Numbered, Action, Shape, G0, G)
    ).

add_to_leaf([], I, Id, [I-g(1, Id, [Id])]).
add_to_leaf([I0-g(L0, F, Ids)|T], I, Id, G) :-
    compare(O, I0, I),
    (   O == (=)
    ->  L is L0 + 1, G = [I-g(L, F, [Id|Ids])|T]
    ;   O == (<)
    ->  G = [I0-g(L0, F, Ids)|G1],
        add_to_leaf(T, I, Id, G1)
    ;   G = [I-g(1, Id, [Id]), I0-g(L0, F, Ids)|T]
    ).

%   reading_mask(+Model-Key, +I, +Form, +Group, +N0, +Want, +Shape, +Wraps, -Mask): Mask
%   holds the cells of the bitset Want (and others asked about before) for which
%   reading Form of leaf I holds on the instances of Group reaching it (leaf_holds/6)
reading_mask(Model-Key, I, F, g(Len, _, Ids), N0, Want, Shape, Wraps, Hold) :-
    (   law_memo_holds(Model, Key, I, F, Len0, Judged0, Hold0)
    ->  Stored = s(Len0, Judged0, Hold0)
    ;   Len0 = 0, Judged0 = 0, Hold0 = 0, Stored = none
    ),
    form_leaves(F, Shape, Wraps, Leaves),
    (   Len > Len0, Hold0 =\= 0
    ->  New is Len - Len0,              % the cells held so far, on the instances since
        length(NewIds, New),
        append(NewIds, _, Ids),
        instances(NewIds, Model, NewPNs),
        mask_cells(Hold0, Held),
        include(cell_holds(Leaves, N0, NewPNs), Held, Held1),
        cells_mask(Held1, 0, Hold1)
    ;   Hold1 = Hold0
    ),
    Fresh is Want /\ \ Judged0,
    (   Fresh =:= 0
    ->  Judged = Judged0, Hold = Hold1
    ;   instances(Ids, Model, PNs),     % cells not asked about before, on every instance
        mask_cells(Fresh, FreshCells),
        include(cell_holds(Leaves, N0, PNs), FreshCells, FreshHeld),
        cells_mask(FreshHeld, Hold1, Hold),
        Judged is Judged0 \/ Fresh
    ),
    (   Stored == s(Len, Judged, Hold)
    ->  true
    ;   retractall(law_memo_holds(Model, Key, I, F, _, _, _)),
        assertz(law_memo_holds(Model, Key, I, F, Len, Judged, Hold)),
        (   Stored == none -> law_memo_bound(Model, 25) ; true )
    ).

%   law_memo_bound(+Model, +More): More cells kept; past the bound the model's memo is
%   forgotten (a count per model, not predicate_property/2, which counts the clauses)
law_memo_bound(Model, More) :-
    law_memo_limit(Max),
    flag(law_memo_size(Model), N, N + More),
    (   N + More > Max -> forget_law_memo(Model) ; true ).

%   cell_leaf(+Form, +C, +Shape, +Wraps, +N0, -Leaf): reading Form stated for cell C, as
%   leaf_holds/6 states it: beyond the view the class of C's next label in N0 (the
%   first instance at the leaf), `beyond` if no instance reaches the leaf (N0 = none)
cell_leaf(F, C, Shape, Wraps, N0, Leaf) :-
    (   abs_leaf(C, Shape, Wraps, none, F, Leaf0)
    ->  Leaf = Leaf0
    ;   N0 == none
    ->  Leaf = beyond
    ;   arg(C, N0, K),
        Leaf = class(K)
    ).

%   form_leaves(+Form, +Shape, +Wraps, -Leaves): Leaves is l(L1, ..., Ln), Lc reading
%   Form stated for grid cell c of the view (abs_leaf/6), `beyond` where it reads beyond
%   the view; made once per form and kept in a global variable (read without a copy,
%   unlike a clause: the table has a leaf per cell)
form_leaves(F, Shape, Wraps, Leaves) :-
    Key = Shape/Wraps/F,
    (   nb_current(tree_relative_form_leaves, Assoc0) -> true ; empty_assoc(Assoc0) ),
    (   get_assoc(Key, Assoc0, Leaves0)
    ->  Leaves = Leaves0
    ;   Shape = H-W, G is H * W,
        findall(L, ( between(1, G, C),
                     (   abs_leaf(C, Shape, Wraps, none, F, L0) -> L = L0 ; L = beyond ) ),
                Ls),
        Leaves =.. [l|Ls],
        put_assoc(Key, Assoc0, Leaves, Assoc),
        nb_setval(tree_relative_form_leaves, Assoc)
    ).

%   cell_holds(+Leaves, +N0, +PNs, +C): the reading whose leaves are Leaves
%   (form_leaves/4), stated for C, predicts C's next label on the P-N instances PNs (of
%   a leaf whose first instance's next percept is N0), as leaf_holds/6 has it
cell_holds(Leaves, N0, PNs, C) :-
    arg(C, Leaves, Leaf0),
    (   Leaf0 \== beyond
    ->  leaf_agrees(Leaf0, C, PNs)
    ;   N0 == none
    ->  true
    ;   arg(C, N0, K),
        class_agrees(PNs, C, K)
    ).

first_next(_, none, N0) :- !,
    N0 = none.
first_next(Model, Id, N0) :-
    experience_instance(Model, Id, _, _, N0).

instances([], _, []).
instances([Id|Ids], Model, [P-N|PNs]) :-
    experience_instance(Model, Id, P, _, N),
    instances(Ids, Model, PNs).

cells_mask([], M, M).
cells_mask([C|Cs], M0, M) :-
    M1 is M0 \/ (1 << C),
    cells_mask(Cs, M1, M).

mask_cells(0, Cs) :- !,
    Cs = [].
mask_cells(M, [C|Cs]) :-
    C is lsb(M),
    M1 is M xor (1 << C),
    mask_cells(M1, Cs).

                 /*******************************
                 *      ACROSS VIEW SIZES       *
                 *******************************/

%!  transfer_trees(+Pairs, +FromShape, +Wraps, +NAttrs, +ToShape, -ToPairs) is det.
%
%   The trees of a model of view FromShape (H-W, NAttrs attributes) for a view of
%   ToShape: every grid cell takes the model's most shared relative law (relative_law/5),
%   except a cell at the same offset from the agent as the agent's cell or one of its
%   neighbours in the model that follows another law (such as the cell in front of the
%   agent, which `pickup` empties): it takes that cell's law (own_laws/6). Attributes
%   keep their trees, their references to grid cells at the same offsets from the
%   agent. Where the law reads beyond a view that does not wrap, the leaf is the class
%   the model's own border cells give there (none: such a cell has no tree). Raises
%   domain_error(relative_model, ...) unless the law is shared by at least half the
%   model's grid cells (its laws are not relative: its cells do not correspond across
%   sizes).
transfer_trees(Pairs, From, Wraps, NAttrs, To, ToPairs) :-
    From = H-W, NCells is H * W,
    length(Pairs, NT),
    (   relative_law(Pairs, From, Wraps, Law, Shared)
    ->  length(Shared, NS)
    ;   NS = 0
    ),
    (   2 * NS >= NCells
    ->  law_beyond(Pairs, Law, From, Wraps, Beyond),
        own_laws(Pairs, Law, From, Wraps, Beyond, Own),
        To = H2-W2, G2 is H2 * W2,
        findall(C-T,
                ( between(1, G2, C),
                  agent_offset(C, To, O),
                  (   memberchk(O-Rel, Own),
                      absolute(Rel, C, To, Wraps, Beyond, T0)
                  ->  T = T0
                  ;   absolute(Law, C, To, Wraps, Beyond, T)
                  ) ),
                GridPairs),
        G is H * W,
        findall(C2-T,
                ( member(C-T0, Pairs), C > G, C =< G + NAttrs,
                  C2 is G2 + C - G,
                  relative_tree(T0, C, From, Wraps, Rel),
                  absolute(Rel, C2, To, Wraps, Beyond, T) ),
                AttrPairs),
        append(GridPairs, AttrPairs, ToPairs)
    ;   format(atom(Why), 'only ~d of its ~d cells (~d with a tree) share one relative law',
               [NS, NCells, NT]),
        domain_error(relative_model, Why)
    ).

%   law_beyond(+Pairs, +Law, +Shape, +Wraps, -Beyond): the class the model's cells
%   follow where Law reads beyond its view (the first such cell's), or `none`
law_beyond(Pairs, Law, Shape, Wraps, Beyond) :-
    Shape = H-W, G is H * W,
    (   Wraps \== true,
        member(C-T, Pairs), C =< G,
        \+ absolute(Law, C, Shape, Wraps, none, _),
        absolute(Law, C, Shape, Wraps, '$beyond', Pattern),
        beyond_class(Pattern, T, K)
    ->  Beyond = K
    ;   Beyond = none
    ).

%   the class tree T has where Pattern has class('$beyond') (and T is Pattern otherwise)
beyond_class(Pattern, T, K) :-
    copy_term(Pattern, P1),
    beyond_var(P1, K, P2),
    P2 = T,
    atom(K).

beyond_var(T0, K, T) :-
    map_tree(=, beyond_leaf_var(K), T0, T).

beyond_leaf_var(K, class('$beyond'), class(K)) :- !.
beyond_leaf_var(_, L, L).

%   the agent's cell and its eight neighbours in the model that follow another law
%   than Law, as Offset-RelativeTree pairs. Only these: they are where an action acts
%   on the world (the cell in front, the agent's own), while a farther cell with a law
%   of its own has it from what its world's size happened to show there (a cell four
%   rows behind the agent in a 6x6 world is never empty); in the new view it follows
%   the law
own_laws(Pairs, Law, Shape, Wraps, Beyond, Own) :-
    Shape = H-W, G is H * W,
    findall(O-Rel,
            ( member(C-T, Pairs), C =< G,
              agent_offset(C, Shape, O), O = DR-DC,
              abs(DR) =< 1, abs(DC) =< 1,
              \+ absolute(Law, C, Shape, Wraps, Beyond, T),
              relative_tree(T, C, Shape, Wraps, Rel) ),
            Own).
