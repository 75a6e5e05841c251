/*  LEAD1 world-model learner: what a rebuild reuses from the builds before it.
*/
:- module(tree_reuse,
          [ ensure_memo_tag/2,          % +Model, +Tag
            memo_housekeeping/2,        % +Model, +Limit
            memo_memory_bound/4,        % +Model, +NAttrs, +Count, +MB
            memo_memory_bound/5,        % +Model, +NAttrs, +Count, +MB, +Pending
            set_memo_cap/2,             % +Tag, +MB
            add_memo_entries/3,         % +Model, +N, -Total
            clear_memo/1,               % +Model
            forget_memo/1,              % +Tag
            new_since_built/5,          % +Tag, +Cell, +Id, +NewBit, -Delta
            set_cell_built/3,           % +Tag, +Cell, +Count
            known_answer/4,             % +S, +R, +Ctx, -Res
            remember_answer/5,          % +S, +R, +Ctx, +Res, +Open
            open_before/3,              % +S, +Ctx, -Open
            node_kids/7,                % +S, +SC, +Path, +R, +Ctx, -Cands, -Key
            record_failed/4             % +Key, +R, +S, +Failed
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(aggregate)).
:- use_module('../experience').
:- use_module(tree_node).
:- use_module('../record_arg').
:- set_prolog_flag(optimise, true).   % arithmetic compiled inline (this file only)

goal_expansion(G, E) :- record_arg_expansion(G, E).

/** <module> Reuse across rebuilds: the memo, split states and failure records

The answers of the search (tree_search) that stay true when instances are added, kept
per memo tag (`Model/SearchOrder`) for as long as the experience store keeps its
generation (ensure_memo_tag/2):

  - the memo (memo/5): the result of solving a subset at a remaining depth, for a cell
    (the DL8.5 / MurTree idea). Instances never change, so a subset that does not contain
    a new instance keeps its answer across rebuilds; and a subset that had no tree within
    a depth still has none when an instance is added (trees restrict), so the failure of
    S \ {new} answers S, where \ {new} is every instance added since the cell was last
    built (cell_built/3, new_since_built/5). A tree found at a rebuild's root is not
    kept (tree_search:unused_answer/3: the next rebuild's root is another subset). With
    max_depth `auto` (ctx `across`) an answer at one remaining depth also answers
    another: a failure every smaller one, a tree of depth E every one from E up
    (answer_across/3), and root trees are kept;
  - open attributes (in the memo entry of S at R = 1, open(Result, Open)): at remaining
    depth 1, the attributes that could still split S with leaf children only; an
    update's S + {new} tries only those;
  - split states (node_kids/7): the ranking of a node at depth R >= 2, per path of tests
    from the root; the next rebuild's node at that path (the same tests on more
    instances) recomputes only the children the added instances reach, and the utility
    only of the attributes whose changed children changed their leaf or classes;
  - failure records (path_failed/4, record_failed/4): the attributes that failed at a
    path; they fail on every superset there and are left out.

Every store is a dynamic predicate of this module but for the split states themselves,
which are in the recorded database under a per-path key (state_key/2 lists the keys of
a tag): a state is replaced at nearly every rebuild of its node, and recordz/erase of
such a term (a child list per attribute) costs about two thirds of assertz/erase
(measured), the one kind of store not compiled to a clause. See
docs/reconstruction.md#the-learner.
*/

:- dynamic
    memo/5,                             % Tag, Cell, R, Subset, Result (at R = 1 after an
                                        % expansion: open(Result, Attrs), remember_answer/5)
    cell_built/3,                       % Tag, Cell, Count of instances at its last build
    state_key/2,                        % Tag, Key of a split state (see node_kids/7)
    path_failed/4,                      % Key, R, Subset, Attrs (see record_failed/4)
    memo_gen/3,                         % Model, Tag, Generation
    memo_entries/2.                     % Model, nodes memoised since the memo was cleared

                 /*******************************
                 *      TAGS AND LIFETIME       *
                 *******************************/

%!  ensure_memo_tag(+Model:atom, +Tag:atom) is det.
%
%   Tag's memo is that of the experience store's current generation (else forgotten).
ensure_memo_tag(Model, Tag) :-
    experience_state(Model, Gen, _),
    (   memo_gen(Model, Tag, Gen)
    ->  true
    ;   forget_memo(Tag),
        retractall(memo_gen(Model, Tag, _)),
        assertz(memo_gen(Model, Tag, Gen))
    ).

%!  memo_housekeeping(+Model:atom, +Limit:integer) is det.
%
%   Forget Model's memo once it holds more than Limit entries.
memo_housekeeping(Model, Limit) :-
    (   memo_entries(Model, N), N > Limit
    ->  clear_memo(Model)
    ;   true
    ).

%!  memo_memory_bound(+Model:atom, +NAttrs:integer, +Count:integer, +MB) is det.
%
%   Forget Model's memo once what it keeps is estimated to take more than MB megabytes
%   (`inf`: no bound); Count instances are stored (an entry's key is a set of them).
%   memo_housekeeping/2 counts entries, and an entry is small; a split state holds a
%   child list for each of the NAttrs attributes, so on a large view (226 attributes at
%   15x15: about 120 KB a state, measured) a few thousand states outweigh the whole
%   memo. The estimate (about 300 bytes an entry, 560 bytes per attribute of a state,
%   and a bit per instance in each instance set) reads counters, it walks nothing.
%   Clearing changes no tree: the memo only saves work.
memo_memory_bound(Model, NAttrs, Count, MB) :-
    memo_memory_bound(Model, NAttrs, Count, MB, 0).

%!  memo_memory_bound(+Model:atom, +NAttrs:integer, +Count:integer, +MB,
%!                    +Pending:integer) is det.
%
%   memo_memory_bound/4 within a learn, between two cells: Pending nodes were memoised
%   by the cells built so far and are not yet counted (add_memo_entries/3 counts them
%   when the learn ends). One learn of many cells over many instances fills the memo
%   far past MB before its end (grieco_mapk, 53 variables, 80,000 instances: 2.3 GB
%   after 77 CPU s), so tree:learn_model/2 checks the bound before each cell. After a
%   clear here the count starts at -Pending, so that it is again the nodes memoised
%   since the clear once the learn's nodes are added.
memo_memory_bound(_, _, _, inf, _) :- !.
memo_memory_bound(Model, NAttrs, Count, MB, Pending) :-
    (   memo_entries(Model, NE0) -> true ; NE0 = 0 ),
    NE is NE0 + Pending,
    aggregate_all(sum(N), ( memo_gen(Model, Tag, _), flag(lead1_states(Tag), N, N) ), NS),
    Set is Count // 8,                  % bytes of an instance set (a bit per instance)
    Bytes is NE * (300 + Set) + NS * (NAttrs * 560 + Set),
    (   Bytes > MB * 1048576
    ->  clear_memo(Model),
        (   Pending =:= 0 -> true ; Start is -Pending, assertz(memo_entries(Model, Start)) )
    ;   true
    ).

%!  add_memo_entries(+Model:atom, +N:integer, -Total:integer) is det.
%
%   Count N more memo entries (nodes expanded) for Model; Total since the last clear.
add_memo_entries(Model, N, Total) :-
    (   retract(memo_entries(Model, T0)) -> true ; T0 = 0 ),
    Total is T0 + N,
    assertz(memo_entries(Model, Total)).

%!  clear_memo(+Model:atom) is det.
%
%   Forget every memoised subproblem of Model (the next build starts cold).
clear_memo(Model) :-
    forall(retract(memo_gen(Model, Tag, _)),
           forget_memo(Tag)),
    retractall(memo_entries(Model, _)).

%!  forget_memo(+Tag:atom) is det.
%
%   Forget everything kept under Tag.
forget_memo(Tag) :-
    flag(lead1_states(Tag), _, 0),
    flag(lead1_memo_bytes(Tag), _, 0),
    retractall(memo(Tag, _, _, _, _)),
    retractall(cell_built(Tag, _, _)),
    forall(retract(state_key(Tag, Key)),
           ( forall(recorded(Key, _, Ref), erase(Ref)),
             retractall(path_failed(Key, _, _, _)) )).

%!  new_since_built(+Tag, +Cell, +Id, +NewBit, -Delta) is det.
%
%   The instances added since Cell was last built (at least the new one, Id): the memo
%   holds the answers for the subsets without them.
new_since_built(Tag, Cell, Id, NewBit, Delta) :-
    (   cell_built(Tag, Cell, C0), C0 < Id
    ->  Delta is ((1 << (Id + 1)) - 1) xor ((1 << (C0 + 1)) - 1)
    ;   Delta = NewBit
    ).

%!  set_cell_built(+Tag, +Cell, +Count) is det.
%
%   Cell was built from instances 1..Count.
set_cell_built(Tag, Cell, Count) :-
    retractall(cell_built(Tag, Cell, _)),
    assertz(cell_built(Tag, Cell, Count)).

                 /*******************************
                 *            THE MEMO          *
                 *******************************/

%!  set_memo_cap(+Tag:atom, +MB) is det.
%
%   Tag's memo takes no more answers (memo/5) once those it holds take
%   about MB megabytes (`inf`: no cap); they are counted as they are stored (an answer's
%   instance set is a bit per instance, and about 300 bytes besides). The checks of
%   memo_memory_bound/4,5 come between two cells' searches; the search of one cell can
%   fill the memo by itself: remy_tumorigenesis's 35 cells over 80,000 instances (10 KB
%   a set) took 3.9 GB. Past the cap the search finds the same answers again where it
%   meets them (the memo only saves work): the same trees.
set_memo_cap(Tag, MB) :-
    (   MB == inf -> Cap = 0 ; Cap is MB * 1048576 ),
    flag(lead1_memo_cap(Tag), _, Cap).

%   memo_room(+Tag, +S): room for one more answer on S (counted); 0: no cap
memo_room(Tag, S) :-
    flag(lead1_memo_cap(Tag), Cap, Cap),
    (   Cap =:= 0
    ->  true
    ;   Bytes is 300 + (msb(S) + 8) // 8,
        flag(lead1_memo_bytes(Tag), B, B + Bytes),
        B + Bytes =< Cap
    ).

%!  known_answer(+S, +R, +Ctx, -Res) is semidet.
%
%   Res (tree(T) or fail) is known for S at remaining depth R: memoised, or inherited:
%   S \ {new} had no tree within R or more, so S has none (memoised now).
known_answer(S, R, Ctx, Res) :-
    ctx_tag(Ctx, Tag), ctx_cell(Ctx, Cell),
    (   memo(Tag, Cell, R, S, Res0)
    ->  memo_result(Res0, Res)
    ;   ctx_across(Ctx, true),
        memo(Tag, Cell, R0, S, Res0),
        memo_result(Res0, Res1),
        answer_across(Res1, R0, R)
    ->  Res = Res1
    ;   inherited_failure(S, R, Ctx)
    ->  Res = fail,
        (   memo_room(Tag, S) -> assertz(memo(Tag, Cell, R, S, fail)) ; true )
    ).

%!  remember_answer(+S, +R, +Ctx, +Res, +Open) is det.
%
%   Res is the answer for S at R; Open (attribute J at bit 4J) the attributes that can
%   split S at remaining depth 1 with leaf children only (`none` at R > 1): kept in one
%   entry, one assertz a node, if the memo has room (set_memo_cap/2).
remember_answer(S, R, Ctx, Res, Open) :-
    ctx_tag(Ctx, Tag), ctx_cell(Ctx, Cell),
    (   \+ memo_room(Tag, S)
    ->  true
    ;   Open == none
    ->  assertz(memo(Tag, Cell, R, S, Res))
    ;   assertz(memo(Tag, Cell, R, S, open(Res, Open)))
    ).

memo_result(open(Res0, _), Res) => Res = Res0.
memo_result(Res0, Res) => Res = Res0.

%   answer_across(+Res, +R0, +R): the answer Res of a subset at remaining depth R0 is
%   its answer at R too. A failure at R0 >= R is one at R (the search is complete: a
%   tree within R would be one within R0). A tree of depth E found at R0 is the one
%   found at every R from E to R0: the candidates before the one taken failed at
%   R0 - 1, so fail at R - 1, and the children of the one taken, by induction, have
%   the same trees (tree_search:auto_cell/3 relies on the same two facts).
answer_across(fail, R0, R) => R0 >= R.
answer_across(tree(T), R0, R) => R0 > R, searched_depth(T, E), E =< R.

%   (the answer matched against `fail` in the entry itself: a tree answer is not
%   copied out of the clause only to be compared)
inherited_failure(S, R, Ctx) :-
    before_update(S, Ctx, S0, Tag, Cell),
    (   memo(Tag, Cell, R0, S0, fail)
    ;   memo(Tag, Cell, R0, S0, open(fail, _))
    ),
    R0 >= R,
    !.

%   before_update(+S, +Ctx, -S0, -Tag, -Cell): S holds instances added since the cell's
%   last build; S0 is S without them (the subset that build may have solved).
before_update(S, Ctx, S0, Tag, Cell) :-
    ctx_delta(Ctx, Delta),
    Delta =\= 0,
    S /\ Delta =\= 0,
    S0 is S /\ \ Delta,
    ctx_tag(Ctx, Tag), ctx_cell(Ctx, Cell).

%!  open_before(+S, +Ctx, -Open) is semidet.
%
%   The attributes still open (remember_answer/5) on S without the added instances. An
%   attribute with a non-leaf child on S has one on every superset of S (impure and
%   non-predictive stays so), as has one pruned by a conflicting pair, so an update's
%   S + {new} need only try these.
open_before(S, Ctx, Open) :-
    before_update(S, Ctx, S0, Tag, Cell),
    memo(Tag, Cell, 1, S0, open(_, Open)),
    !.

                 /*******************************
                 *   SPLIT STATES AND FAILURES  *
                 *******************************/

%!  record_failed(+Key, +R, +S, +Failed) is det.
%
%   The attributes of Failed (attribute J at bit J) have no tree within R on S, so none
%   on any superset of S at the same tests (a non-leaf child that fails only grows):
%   node_kids/7 leaves them out there.
record_failed(Key, R, S, Failed) :-
    (   retract(path_failed(Key, R, _, F0)) -> true ; F0 = 0 ),
    F is F0 \/ Failed,
    assertz(path_failed(Key, R, S, F)).

%   the attributes known to fail on S at depth R or more (Skip), and those known to
%   fail at the most depth the path can have (Drop: their children are not needed)
path_skip(Key, S, R, MaxR, Skip, Drop) :-
    (   Key == none
    ->  Skip = 0, Drop = 0
    ;   findall(R0-F, ( path_failed(Key, R0, Sf, F), Sf /\ S =:= Sf ), RFs),
        failed_from(RFs, R, MaxR, 0, Skip, 0, Drop)
    ).

%   failed_from(+RFs, +R, +MaxR, +Skip0, -Skip, +Drop0, -Drop): the union of the F
%   recorded at R or more (Skip), and at MaxR or more (Drop)
failed_from([], _, _, Skip, Skip, Drop, Drop).
failed_from([R0-F|RFs], R, MaxR, Skip0, Skip, Drop0, Drop) :-
    (   R0 >= R -> Skip1 is Skip0 \/ F ; Skip1 = Skip0 ),
    (   R0 >= MaxR -> Drop1 is Drop0 \/ F ; Drop1 = Drop0 ),
    failed_from(RFs, R, MaxR, Skip1, Skip, Drop1, Drop).

%!  node_kids(+S, +SC, +Path, +R, +Ctx, -Cands, -Key) is det.
%
%   The candidates NU-cand(J, Branches, Other) of S at remaining depth R >= 2, or
%   NU-kids(J, Children, Other) for one kept from the state (its branches made when it
%   is tried, tree_node:leaves_candidate/2) (unordered; Branches and Children without
%   their instance sets: tree_search finds them again), and the key of the node's split
%   state. The state, recorded under Key as ss(S, BRef, Skip) and kc(Kids, Cands) (BRef
%   the reference of the second, record_stripped/5): Kids the list [L1, ..., Lm], Lj
%   the children ch(V, 0, Leaf, 0) of every value V of attribute j on S (value order;
%   one child, S itself, for an attribute with a single value on S; `failed` for an
%   attribute dropped, see below), Cands the list [C1, ..., Cm], Cj attribute j's
%   candidate as NU-k(J, Other, LC) (strip_cand/3) or `none` (lists, as update_kids/12
%   walks them and makes them: no term made of them to record, nor back to compare). The state of the node last expanded at
%   Path (a subset S0 of S: the same tests on fewer instances) is brought up to date
%   with the instances of S \ S0 only (change_children/9): a child's leaf depends on
%   its instances only, a non-leaf child stays one when instances are added, and an
%   attribute's utility and `other` group stay the same when its changed children keep
%   their leaf and classes and take part in no group of identical leaves. Attributes
%   that failed at Path on a subset of S at depth R or more (record_failed/4) are no
%   candidates; those that failed at the most depth Path can have are no longer kept.
node_kids(S, SC, Path, R, Ctx, Cands, Key) :-
    ctx_tag(Ctx, Tag), ctx_cell(Ctx, Cell),
    ctx_nattrs(Ctx, NAttrs),
    state_key(Ctx, Tag, Cell, Path, Key),
    ctx_max_depth(Ctx, Max),
    length(Path, Depth),
    MaxR is Max - Depth,
    path_skip(Key, S, R, MaxR, Skip, Drop),
    (   Key \== none,
        recorded(Key, ss(S0, BRef, Skip0), Ref0),
        S0 /\ \ S =:= 0
    ->  instance(BRef, kc(Kids0, CT0)),
        D is S xor S0,
        (   D =:= 0, Skip0 =:= Skip
        ->  KL = Kids0,
            CL = CT0
        ;   popcount(D) =< 16
        ->  delta_instances(D, S0, Ctx, Xs),
            update_kids(1, NAttrs, Kids0, CT0, Xs, S, SC, Skip-Drop, Ctx, KL, CL, CL0),
            erase(Ref0),
            (   Kids0 == KL,
                CT0 == CL0
            ->  recorda(Key, ss(S, BRef, Skip))     % the same children and candidates
            ;   erase(BRef),
                record_stripped(Key, S, KL, CL0, Skip)
            )
        ;   scratch_kids(1, NAttrs, S, SC, Skip-Drop, Ctx, KL, CL, LCL),
            erase(Ref0), erase(BRef), record_state(Key, S, KL, CL, LCL, Skip)
        )
    ;   scratch_kids(1, NAttrs, S, SC, Skip-Drop, Ctx, KL, CL, LCL),
        (   Key == none
        ->  true
        ;   forall(recorded(Key, _, Ref), erase(Ref)),
            record_state(Key, S, KL, CL, LCL, Skip)
        )
    ),
    node_cands(CL, KL, Cands).

%   node_cands(+CL, +KL, -Cands): the candidates of CL (`none` left out), a kept one,
%   NU-k(J, Other, LC), as NU-kids(J, L, Other) with its children L (of KL): a state
%   keeps a candidate's branches only as its children (strip_cand/3)
node_cands([], [], []).
node_cands([C|Cs], [L|Ls], Cands) :-
    (   C == none
    ->  Cands = Cands1
    ;   C = NU-k(J, O, _)
    ->  Cands = [NU-kids(J, L, O)|Cands1]
    ;   Cands = [C|Cands1]
    ),
    node_cands(Cs, Ls, Cands1).

%   the recorded-database key of the split state of Path (kept in state_key/2 for
%   forget_memo/1), or `none`: a full build (no instance added since a last build) keeps
%   no split states, as it would not use them. The key is made from the SHA-1 of
%   Tag-Cell-Path (ground), about half the CPU of writing them out with format/3
%   (one key a node expanded: 41,000 in task 10's trial)
state_key(Ctx, Tag, Cell, Path, Key) :-
    (   ( Tag == none ; ctx_delta(Ctx, 0) )
    ->  Key = none
    ;   variant_sha1(Tag-Cell-Path, Hash),
        atom_concat(lead1_tree_ss_, Hash, Key),
        (   state_key(Tag, Key)
        ->  true
        ;   assertz(state_key(Tag, Key)),
            flag(lead1_states(Tag), N, N + 1)   % counted for memo_memory_bound/4
        )
    ).

%   the state (Skip: the attributes left out of its candidates) is recorded without the
%   children's instance sets (S /\ B again when used): a small term to copy
record_state(Key, S, KL, CL, LCL, Skip) :-
    maplist(strip_kids, KL, KL0),
    maplist(strip_cand, CL, LCL, CL0),
    record_stripped(Key, S, KL0, CL0, Skip).

%   Two records under Key: kc(KL, CL), and in front of it ss(S, BRef, Skip), BRef
%   the reference of the first. An update of the node mostly leaves its children and
%   candidates as they were (task 10: two updates in three), and then only the small
%   ss/3 record is replaced; the big one is copied in again only when it changed.
record_stripped(Key, S, KL, CL, Skip) :-
    recordz(Key, kc(KL, CL), BRef),
    recorda(Key, ss(S, BRef, Skip)).

strip_ch(ch(V, _, Leaf, _), ch(V, 0, Leaf, 0)).

strip_kids(failed, failed) :- !.
strip_kids(L, L0) :- maplist(strip_ch, L, L0).

%   a candidate kept in a state as NU-k(J, Other, LC): its branches are its children but
%   those of Other's leaf (aggregate_other/3), made again from them when it is tried
%   (tree_node:leaves_candidate/2); a state's record is half the size to copy. LC is
%   lc(NC, Bits, Counts), Bits the classes its leaves cover and Counts the terms of its
%   utility (tree_node:kid_candidate/7) when the cell had NC classes. A state made from
%   scratch keeps them too (tree_node:scratch_kids/9): a candidate kept from it then
%   skips the class test of the classes its leaves do not cover, and can have its
%   utility brought up to date (gained_attr/7)
strip_cand(none, _, none).
strip_cand(NU-cand(J, _, O), LC, NU-k(J, O0, LC)) :-
    (   O == none -> O0 = none ; strip_ch(O, O0) ).

%   leaf_classes(+LC0, +Ctx, -LC): the class bits of a kept candidate's leaves, or -1
%   (every class) where not known: a class's bit is its position among the cell's
%   classes, which moves when the cell has a class more
leaf_classes(LC0, Ctx, LC) :-
    (   LC0 = lc(NC, Bits, _), ctx_nclasses(Ctx, NC)
    ->  LC = Bits
    ;   LC = -1
    ).

%   delta_instances(+D, +S0, +Ctx, -Xs): the instances of D as d(IM, t(T, Bit)), IM
%   the im(Action, Packed, Percept) term, T the instances of S0 of its class (its class
%   is one S0 /\ B has if T /\ B =\= 0: same_classes/2), Bit its class bit
delta_instances(D, S0, Ctx, Xs) :-
    (   D =:= 0
    ->  Xs = []
    ;   I is lsb(D),
        ctx_instances(Ctx, IMs),
        arg(I, IMs, X),
        ctx_class_pos(Ctx, CP),
        ctx_class_nbits(Ctx, CNB),
        arg(I, CP, P), arg(P, CNB, NB),
        T is S0 /\ \ NB,
        ctx_inst_bit(Ctx, IB),
        arg(I, IB, Bit),
        Xs = [d(X, t(T, Bit))|Xs1],
        D1 is D xor (1 << I),
        delta_instances(D1, S0, Ctx, Xs1)
    ).

update_kids(J, NAttrs, Kids0, CT0, Xs, S, SC, SD, Ctx, KL, CL, CLs) :-
    (   J > NAttrs
    ->  KL = [], CL = [], CLs = []
    ;   SD = Skip-Drop,
        Kids0 = [Old|Kids1],
        CT0 = [C0|CT1],
        (   Drop /\ (1 << J) =\= 0
        ->  L = failed, C = none, C0s = none
        ;   Old \== failed,
            quiet_attr(Old, C0, J, Skip, Xs, Ctx, C)
        ->  L = Old, C0s = C
        ;   Old \== failed,
            gained_attr(Old, C0, J, Skip, Xs, Ctx, C)
        ->  L = Old, C0s = C
        ;   ctx_attrs(Ctx, Attrs),
            arg(J, Attrs, VB),
            (   Old == failed
            ->  all_children(VB, S, SC, Ctx, LF),
                maplist(strip_ch, LF, L),
                Keep0 = false
            ;   ctx_ncells(Ctx, NCells),
                changed_values(Xs, J, NCells, CV0),
                (   CV0 = [_] -> CV = CV0 ; keysort(CV0, CV) ),
                (   C0 = _-k(_, _, LC0), Skip /\ (1 << J) =:= 0
                ->  Keep1 = nodes,
                    leaf_classes(LC0, Ctx, LC)
                ;   Keep1 = false, LC = 0       % no candidate to keep: Keep unused
                ),
                change_children(CV, VB, Old, S, SC, Ctx, LC, Keep1, Keep0, L)
            ),
            (   Skip /\ (1 << J) =\= 0
            ->  C = none, C0s = none
            ;   Keep0 \== false, C0 \== none,
                (   Keep0 == nodes -> true ; unique_changed(CV, L) )
            ->  C = C0, C0s = C0
            ;   fill_sv(L, S, VB, SC, Ctx, LF1),
                kid_candidate(LF1, J, SC, Ctx, C, LC1, Counts),
                ctx_nclasses(Ctx, NC),
                strip_cand(C, lc(NC, LC1, Counts), C0s)
            )
        ),
        KL = [L|KL1], CL = [C|CL1], CLs = [C0s|CLs1],
        J1 is J + 1,
        update_kids(J1, NAttrs, Kids1, CT1, Xs, S, SC, SD, Ctx, KL1, CL1, CLs1)
    ).

%   quiet_attr(+Old, +C0, +J, +Skip, +Xs, +Ctx, -C) is semidet: attribute J keeps its
%   children Old and its candidate C (C0, or `none`) when the new instances Xs are
%   added, what update_kids/12's general path (change_children/10) would find, found
%   without its lists: four attributes in five of task 10's updates. Either J has one
%   value on S0 and every new instance takes it (the one child stays all of S: no
%   candidate), or J has a kept candidate, is not skipped, and every new instance's
%   child is a non-leaf on S0 that had the instance's class already, or whose class
%   no leaf of the candidate covers (same_classes_in/3: the utility stays).
quiet_attr(Old, C0, J, Skip, Xs, Ctx, C) :-
    Old = [ch(W, _, _, _)|Rest],
    ctx_ncells(Ctx, NCells),
    (   Rest == []
    ->  all_take(Xs, J, NCells, W),
        C = none
    ;   C0 = _-k(_, _, LC0),
        Skip /\ (1 << J) =:= 0,
        (   LC0 = lc(NC, LC, _), ctx_nclasses(Ctx, NC)  % leaf_classes/3, inline
        ->  true
        ;   LC = -1
        ),
        ctx_attrs(Ctx, Attrs),
        nodes_keep(Xs, J, NCells, Old, Attrs, LC),
        C = C0
    ).

%   every new instance has value W at attribute J
all_take([], _, _, _).
all_take([d(im(A, _, P), _)|Xs], J, NCells, W) :-
    (   J =< NCells -> arg(J, P, V) ; V = A ),
    V == W,
    all_take(Xs, J, NCells, W).

%   every new instance's child (its value V at J) is a non-leaf in Old whose classes
%   stay over LC: its class is not in LC, or some instance of S0 of its class (T)
%   takes V (its bits in J's Value-Bits list, looked up only then)
nodes_keep([], _, _, _, _, _).
nodes_keep([d(im(A, _, P), t(T, Bit))|Xs], J, NCells, Old, Attrs, LC) :-
    (   J =< NCells -> arg(J, P, V) ; V = A ),
    memberchk(ch(V, _, OLeaf, _), Old),
    OLeaf == node,
    (   Bit /\ LC =:= 0
    ->  true
    ;   arg(J, Attrs, VB),
        memberchk(V-B, VB),
        T /\ B =\= 0
    ),
    nodes_keep(Xs, J, NCells, Old, Attrs, LC).

%   gained_attr(+Old, +C0, +J, +Skip, +Xs, +Ctx, -C) is semidet: attribute J keeps
%   its children Old, and its kept candidate C0 changes only its utility, when every
%   new instance's child is a non-leaf on S0 (so stays one, and every leaf stays) and
%   some bring it a class of the candidate's leaf classes LC it did not have: each
%   such class's N, formula (2), is one more for each child that gains it, and the
%   utility is brought up to date from the candidate's counts (lc(NC, LC, Counts),
%   tree_node:kid_candidate/7): U less KP/(KP + N) plus KP/(KP + N + 1), exact
%   rationals, so the same number the sum over every class gives (what update_kids/12
%   computed again before: a fifth of the candidates it made in task 10's updates).
gained_attr(Old, C0, J, Skip, Xs, Ctx, C) :-
    Old = [_, _|_],
    C0 = NU0-k(J0, O, lc(NC, LC, Counts0)),
    is_list(Counts0),
    ctx_nclasses(Ctx, NC),
    Skip /\ (1 << J) =:= 0,
    ctx_ncells(Ctx, NCells),
    ctx_attrs(Ctx, Attrs),
    arg(J, Attrs, VB),
    class_gains(Xs, J, NCells, Old, VB, LC, Gs0),
    sort(Gs0, Gs),                      % a child gains a class once
    U0 is -NU0,
    foldl(gain_utility, Gs, U0-Counts0, U-Counts),
    NU is -U,
    C = NU-k(J0, O, lc(NC, LC, Counts)).

%   class_gains(+Xs, +J, +NCells, +Old, +VB, +LC, -Gs): V-Bit for every new instance
%   whose child (value V at J) had no instance of its class (Bit) while LC has it;
%   fails if a new instance's child is not a non-leaf of Old
class_gains([], _, _, _, _, _, []).
class_gains([d(im(A, _, P), t(T, Bit))|Xs], J, NCells, Old, VB, LC, Gs) :-
    (   J =< NCells -> arg(J, P, V) ; V = A ),
    memberchk(ch(V, _, OLeaf, _), Old),
    OLeaf == node,
    (   Bit /\ LC =:= 0
    ->  Gs = Gs1
    ;   memberchk(V-B, VB),
        (   T /\ B =\= 0 -> Gs = Gs1 ; Gs = [V-Bit|Gs1] )
    ),
    class_gains(Xs, J, NCells, Old, VB, LC, Gs1).

gain_utility(_-Bit, U0-Counts0, U-Counts) :-
    gain_count(Counts0, Bit, KP, N, Counts),
    U is U0 - KP rdiv (KP + N) + KP rdiv (KP + N + 1).

%   the counts with one more non-leaf child for class Bit (KP and N: before)
gain_count([B-KP0-N0|T], Bit, KP, N, Counts) :-
    (   B =:= Bit
    ->  KP = KP0, N = N0,
        N1 is N0 + 1,
        Counts = [B-KP0-N1|T]
    ;   Counts = [B-KP0-N0|Counts1],
        gain_count(T, Bit, KP, N, Counts1)
    ).

%   the value V at attribute J of every new instance d(IM, T), as V-T (T: t(Set, Bit))
changed_values([], _, _, []).
changed_values([d(im(A, _, P), T)|Xs], J, NCells, [V-T|VTs]) :-
    (   J =< NCells -> arg(J, P, V) ; V = A ),
    changed_values(Xs, J, NCells, VTs).

%   change_children(+CV, +VB, +Old, +S, +SC, +Ctx, +LC, +Keep0, -Keep, -L): the
%   children of S (without their instance sets) from those of S0 (Old): only the
%   values the new instances take change (CV: their V-T pairs, changed_values/4, in
%   value order). Keep stays `nodes` while every changed child existed on S0 as a
%   non-leaf and its classes among LC (the candidate's leaf classes, the only ones its
%   utility counts) stay, becomes `leaves` once one of them is a leaf that keeps its
%   leaf and classes, and `false` once one changed otherwise (or is new).
change_children([], _, Old, _, _, _, _, K, K, Old).
change_children([V-T|VTs0], VB, Old, S, SC, Ctx, LC, K0, K, L) :-
    same_value(VTs0, V, Ts, VTs),
    memberchk(V-B, VB),
    (   Old = [_, _|_]                  % two values on S0, so on S: no child is all S
    ->  changed_child(V, B, [T|Ts], Old, S, SC, Ctx, LC, K0, K1, Old1),
        change_children(VTs, VB, Old1, S, SC, Ctx, LC, K1, K, L)
    ;   Sv is S /\ B,
        Sv =:= S
    ->  L = [ch(V, 0, node, 0)], K = false
    ;   changed_child(V, B, [T|Ts], Old, S, SC, Ctx, LC, K0, K1, Old1),
        change_children(VTs, VB, Old1, S, SC, Ctx, LC, K1, K, L)
    ).

%   changed_child(+V, +B, +Ts, +Old, +S, +SC, +Ctx, +LC, +Keep0, -Keep, -Old1): the
%   child of value V (value bits B, Ts the new instances' T) brought up to date in the
%   children Old. A non-leaf stays one, without its instance set made (S /\ B); its
%   class mask in the utility (over LC, tree_node:utility/6) stays unless a new
%   instance brings a class of LC it did not have.
changed_child(V, B, Ts, Old, S, SC, Ctx, LC, K0, K, Old1) :-
    (   memberchk(ch(V, _, OLeaf, _), Old)
    ->  (   OLeaf == node
        ->  Old1 = Old,
            (   K0 \== false, same_classes_in(Ts, B, LC) -> K = K0 ; K = false )
        ;   Sv is S /\ B,
            child_leaf(Sv, SC, Ctx, Leaf, _),
            (   K0 \== false, Leaf == OLeaf,
                (   Leaf = class(_)
                ->  true
                ;   same_classes(Ts, B)
                )
            ->  K = leaves
            ;   K = false
            ),
            (   Leaf == OLeaf                   % the same child (children are kept
            ->  Old1 = Old                      % stripped, ch(V, 0, Leaf, 0))
            ;   replace_child(Old, V, Leaf, Old1)
            )
        )
    ;   Sv is S /\ B,
        child_leaf(Sv, SC, Ctx, Leaf, _),
        K = false,
        insert_child(Old, V, Leaf, Old1)
    ).

replace_child([ch(W, X, L0, Y)|T], V, Leaf, R) :-
    (   W == V
    ->  R = [ch(V, 0, Leaf, 0)|T]
    ;   R = [ch(W, X, L0, Y)|R1],
        replace_child(T, V, Leaf, R1)
    ).

insert_child([], V, Leaf, [ch(V, 0, Leaf, 0)]).
insert_child([ch(W, X, L0, Y)|T], V, Leaf, R) :-
    (   V @< W
    ->  R = [ch(V, 0, Leaf, 0), ch(W, X, L0, Y)|T]
    ;   R = [ch(W, X, L0, Y)|R1],
        insert_child(T, V, Leaf, R1)
    ).

%   same_value(+VTs0, +V, -Ts, -VTs): Ts the T of the pairs with key V that lead VTs0,
%   VTs the pairs after them
same_value([], _, [], []).
same_value([W-T|VTs0], V, Ts, VTs) :-
    (   W == V
    ->  Ts = [T|Ts1],
        same_value(VTs0, V, Ts1, VTs)
    ;   Ts = [],
        VTs = [W-T|VTs0]
    ).

%   every changed child is a non-leaf or a leaf no other child has (so in no group of
%   identical leaves: the `other` group and the utility stay)
unique_changed([], _).
unique_changed([V-_|Vs], L) :-
    memberchk(ch(V, _, Leaf, _), L),
    (   Leaf == node -> true ; unique_leaf(L, V, Leaf) ),
    unique_changed(Vs, L).

%   the children's instance sets, and the class bits (in SC) of the class leaves
fill_sv(L, S, VB, SC, Ctx, L1) :-
    ctx_inst_bit(Ctx, IB),
    fill_sv(L, S, VB, VB, SC-IB, L1).

%   the children come in value order, as VB: its pairs are walked once (a lookup from
%   the start should a value not be found ahead); a class leaf's bit is that of its
%   lowest instance (ctx `inst_bit`), not looked up in SC
fill_sv([], _, _, _, _, []).
fill_sv([ch(V, _, Leaf, _)|T], S, VB, VB0, SC-IB, [ch(V, Sv, Leaf, CM)|T1]) :-
    (   value_bits_from(V, VB0, B, VB1)
    ->  true
    ;   memberchk(V-B, VB), VB1 = VB0
    ),
    Sv is S /\ B,
    (   Leaf = class(K)
    ->  (   Sv =\= 0 -> I is lsb(Sv), arg(I, IB, CM) ; memberchk(c(K, _, CM), SC) )
    ;   CM = 0
    ),
    fill_sv(T, S, VB, VB1, SC-IB, T1).

%   same_classes(+Ts, +B): the instances of a child of value bits B that are new are
%   all of classes the child had, S0 /\ B: for each (its T, delta_instances/4), some
%   instance of S0 of its class has the value (a walk of the new instances' T, not of
%   the child's instances; the new ones of B are those whose value it is)
same_classes([], _).
same_classes([t(T, _)|Ts], B) :-
    T /\ B =\= 0,
    same_classes(Ts, B).

%   same_classes_in(+Ts, +B, +LC): same_classes/2 for the classes of LC: each new
%   instance's class is one the child had, or not in LC (-1: every class)
same_classes_in([], _, _).
same_classes_in([t(T, Bit)|Ts], B, LC) :-
    (   Bit /\ LC =:= 0 -> true ; T /\ B =\= 0 ),
    same_classes_in(Ts, B, LC).

%   no child of L but that of V has leaf Leaf
unique_leaf(L, V, Leaf) :-
    \+ ( member(ch(W, _, Leaf1, _), L), W \== V, Leaf1 == Leaf ).
