/*  LEAD1 world-model learner: one node of the search.
*/
:- module(tree_node,
          [ cell_ctx/8,                 % +Ix, +Tag, +Cell, +Delta, +St, +Mode, +Max, -Ctx
            node_classes/4,             % +Classes, +S, +Bit0, -SC
            ctx_node_classes/3,         % +Ctx, +S, -SC
            child_leaf/5,               % +S, +SC, +Ctx, -Leaf, -CM
            all_children/5,             % +VB, +S, +SC, +Ctx, -Children
            kid_candidate/5,            % +Children, +J, +SC, +Ctx, -Cand
            kid_candidate/6,            % +Children, +J, +SC, +Ctx, -Cand, -LC
            kid_candidate/7,            % +Children, +J, +SC, +Ctx, -Cand, -LC, -Counts
            scratch_kids/8,             % +J, +NAttrs, +S, +SC, +Skip-Drop, +Ctx, -KL, -CL
            scratch_kids/9,             % +J, +NAttrs, +S, +SC, +Skip-Drop, +Ctx, -KL, -CL, -LCL
            candidates_in/8,            % +Allowed, +S, +NClasses, +R, +Ctx, -Cands, +Open0, -Open
            node_reps/4,                % +S, +Ctx, -Reps, -NClasses
            leaves_candidate/2,         % +Cand0, -Cand
            conflict_pruned/3,          % +Reps, +Ctx, -Pruned
            highest_pruned/5,           % +S, +Reps, +Ctx, +Pruned0, -Pruned
            attr_name/3,                % +J, +Ctx, -Attr
            searched_depth/2,           % +Tree, -Depth
            value_bits_from/4,          % +V, +VB0, -Bits, -VB
            own_predictive/3,           % +S, +Ctx, -Cell
            ctx_cell/2, ctx_nattrs/2, ctx_ncells/2, ctx_attrs/2, ctx_classes/2,
            ctx_not_equal/2, ctx_class_of/2, ctx_tag/2, ctx_counter/2, ctx_delta/2,
            ctx_mode/2, ctx_pred_masks/2, ctx_instances/2, ctx_ones/2, ctx_max_depth/2,
            set_max_depth_of_ctx/3,
            ctx_rank/2, set_rank_of_ctx/3, ctx_class_nbits/2, ctx_class_pos/2,
            ctx_inst_bit/2, ctx_many/2, ctx_nclasses/2, ctx_across/2, set_across_of_ctx/3,
            ctx_bound/2, set_bound_of_ctx/3, ctx_hitting/2, set_hitting_of_ctx/3,
            ctx_masks/2, ctx_spread/2, ctx_deepen/2, set_deepen_of_ctx/3
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(record)).
:- use_module(tree_index).
:- use_module('../record_arg').
:- set_prolog_flag(optimise, true).   % arithmetic compiled inline (this file only)

/** <module> One node of BuildTree: its leaf, its candidate splits and their utility

What the search (tree_search) and the reuse of split states (tree_reuse) compute at a
node, a subset S of a cell's instances: the classes present (node_classes/4), the leaf S
is, if any (child_leaf/5: a class leaf, a copy of the lowest predictive cell, or, with
the frame rule, a copy of the cell itself), and the candidate splits: the children of an
attribute (all_children/5, split_children/6), the `other` group (aggregate_other/3) and
the utility U, formula (2) (utility/4). See docs/reconstruction.md#the-learner.

Everything a node needs about its cell is in one context record, `ctx` (below), made
once per tree by cell_ctx/8; its fields are read with ctx_<field>/2, compiled to arg/3
(record_arg).
*/

%   ctx(Cell, NAttrs, NCells, Attrs, Classes, NotEqual, ClassOf, Tag, Counter, Delta,
%       Mode, PredMasks, Instances, Ones, MaxDepth)
%     cell        the target cell
%     nattrs, ncells, attrs, pred_masks, instances, ones  from the index (tree_index)
%     classes     the cell's Class-Bits list
%     not_equal   e(NE1, ..., NEn), NEj the complement of the instances whose cell j
%                 equals their class (tree_index:cell_not_equal/3)
%     class_of    i(K1, ...): the class of every instance at the cell
%     pred_masks  here the cell's own array i(M1, ...) of predictive masks
%     tag         the memo tag (tree_reuse), or `none`
%     counter     the search's mutable counter (tree_search)
%     delta       the bits of the instances added since the cell was last built (0 in a
%                 full build)
%     mode        `frame` (search shallowest: a cell that keeps its own label is a copy
%                 of itself, see child_leaf/5), `abstain` (the frame rule, and no
%                 prediction without support: tree_search) or `paper`
%     max_depth   the search's MaxDepth
%     class_pos   i(P1, ..., PCap): Pi the position of instance i's class in `classes`
%                 (tree_index:class_positions/5; slots past the count hold 0)
%     class_nbits n(NB1, ..., NBk): NBp the complement of the instances of the class
%                 at position p (of its Bits in `classes`), so a node finds the
%                 instances of S outside instance i's class by position, in one
%                 operation: NBp for p = Pi
%     inst_bit    i(C1, ..., CCap): Ci the bit of instance i's class in every node's
%                 class masks (a class has the same bit at every node: node_classes/4)
%     rank        `none` (candidates by utility, then index) or ranked(r(R1, ...,
%                 Rn), Groups): the rank of every attribute and the attributes of each
%                 rank, candidates by rank first (search relative: tree.pl's
%                 near_rank/4, tree_search:order_candidates/3)
%     many        `true` if the cell has more classes than many_classes/1 (its node's
%                 classes are then found from the instances, not by a scan of all of
%                 them), else `false`
%     nclasses    the cell's classes (the length of `classes`)
%     across      `true` if the memo answers a subset at one remaining depth from its
%                 answer at another (tree_reuse:known_answer/4; max_depth `auto`, where
%                 one cell is searched at several depths), else `false`
%     bound       `none`, or the signatures of the cell's instances that bound the
%                 depth of a subset's tree from below (tree_bound:depth_bound/4; max_depth
%                 `auto`): a subset whose bound exceeds its remaining depth fails
%                 without a search (tree_bound:below_bound/4)
%     hitting     `none`, or the witnesses of the hitting-set bound (tree_bound:
%                 hitting_bound/5; max_depth `auto`), read by below_bound/4 as `bound`
%     masks       the index's i(X1, ..., XCap), Xi the Label-Bits list of instance i's
%                 percept in label order (bit j: cell j holds the label), what two
%                 percepts that are not packed agree on is read from
%                 (conflict_pruned/3)
%     spread      the steps that take bit j of a mask of cells 1..ncells to bit 4j
%                 (spread_steps/2, bits_nibbles/3)
%     deepen      `true` if every child of a split is the shallowest tree its instances
%                 have within the depth left (option own_first, tree_search:
%                 solve_nodes/5), `false` if the first found within it
:- record ctx(cell, nattrs, ncells, attrs, classes, not_equal, class_of, tag, counter,
              delta, mode, pred_masks, instances, ones, max_depth, rank=none,
              class_nbits, inst_bit, many, nclasses, across=false, bound=none,
              hitting=none, class_pos, masks=none, spread=[], deepen=false).

goal_expansion(G, E) :- record_arg_expansion(G, E).

%!  cell_ctx(+Ix, +Tag, +Cell, +Delta, +St, +Mode, +MaxDepth, -Ctx) is det.
%
%   The context of a search for Cell's tree on index Ix.
cell_ctx(Ix, Tag, Cell, NewBit, St, Mode, Max, Ctx) :-
    ix_ncells(Ix, NCells),
    ix_nattrs(Ix, NAttrs),
    ix_attrs(Ix, Attrs),
    target_data(Ix, Cell, Classes, CL, PM),
    ix_instances(Ix, IMs),
    ix_masks(Ix, MAs),
    nibble_steps(NCells, Steps),
    spread_steps(Steps, Spread),
    ix_ones(Ix, Ones),
    cell_not_equal(Ix, Cell, NotE),
    class_positions(Ix, Cell, Classes, CP, IB),
    class_nbits(Classes, NBs),
    CNB =.. [n|NBs],
    length(Classes, NClasses),
    many_classes(ManyN),
    (   NClasses > ManyN -> Many = true ; Many = false ),
    make_ctx([cell(Cell), nattrs(NAttrs), ncells(NCells), attrs(Attrs), classes(Classes),
              not_equal(NotE), class_of(CL), tag(Tag), counter(St), delta(NewBit),
              mode(Mode), pred_masks(PM), instances(IMs), ones(Ones), max_depth(Max),
              class_pos(CP), class_nbits(CNB), inst_bit(IB), many(Many),
              nclasses(NClasses), masks(MAs), spread(Spread)],
             Ctx).

%   Beyond this many classes (labels of the cell) a node's classes and a child's class
%   mask are found by walking the instances a class at a time (work: the classes
%   present), not by testing every class (work: all of them, at every node and child:
%   quadratic in a large vocabulary). Below it the scan is the cheaper.
many_classes(32).

%   the complement of every class's Bits, in the order of Classes
class_nbits([], []).
class_nbits([_-B|T], [NB|NBs]) :-
    NB is \ B,
    class_nbits(T, NBs).

%!  node_classes(+Classes, +S, +Bit0, -SC) is det.
%
%   The classes present in S as c(K, Bits, Bit), Bits restricted to S, Bit the class's
%   power of two (for coverage masks): Bit0 for the first class of Classes, doubled for
%   each next, present in S or not, so that a class has the same bit at every node
%   (child_leaf/5 finds a pure child's bit by its lowest instance, ctx `inst_bit`).
node_classes([], _, _, []).
node_classes([K-B|T], S, Bit, SC) :-
    X is S /\ B,
    (   X =:= 0
    ->  SC = SC1
    ;   SC = [c(K, X, Bit)|SC1]
    ),
    Bit1 is Bit << 1,
    node_classes(T, S, Bit1, SC1).

%!  ctx_node_classes(+Ctx, +S, -SC) is det.
%
%   node_classes/4 on the context's classes (Bit0 1): by a scan of the classes, or with
%   many classes from the instances of S, the lowest left of each class in turn (the
%   same list: sorted on the bits, which follow the order of `classes`).
ctx_node_classes(Ctx, S, SC) :-
    (   ctx_many(Ctx, false)
    ->  ctx_classes(Ctx, Classes),
        node_classes(Classes, S, 1, SC)
    ;   ctx_class_pos(Ctx, CP),
        ctx_class_nbits(Ctx, CNB),
        ctx_inst_bit(Ctx, IB),
        ctx_class_of(Ctx, CL),
        instance_classes(S, CP, CNB, IB, CL, SC0),
        sort(3, @<, SC0, SC)
    ).

instance_classes(S, CP, CNB, IB, CL, SC) :-
    (   S =:= 0
    ->  SC = []
    ;   I is lsb(S),
        arg(I, CP, P), arg(P, CNB, NB),
        arg(I, IB, Bit),
        arg(I, CL, K),
        X is S /\ \ NB,
        S1 is S /\ NB,
        SC = [c(K, X, Bit)|SC1],
        instance_classes(S1, CP, CNB, IB, CL, SC1)
    ).

%   the class bits of the instances of S (a subset of the node's), a class at a time
instance_coverage(S, CP, CNB, IB, Cov0, Cov) :-
    (   S =:= 0
    ->  Cov = Cov0
    ;   I is lsb(S),
        arg(I, CP, P), arg(P, CNB, NB),
        arg(I, IB, Bit),
        Cov1 is Cov0 \/ Bit,
        S1 is S /\ NB,
        instance_coverage(S1, CP, CNB, IB, Cov1, Cov)
    ).

%!  child_leaf(+S, +SC, +Ctx, -Leaf, -CM) is det.
%
%   Leaf is class(K) (CM its class bit), copy(J) or node (CM 0: their class masks are
%   found by utility/4 when needed).
child_leaf(S, _SC, Ctx, Leaf, CM) :-
    I0 is lsb(S),
    (   ctx_mode(Ctx, Mode), Mode \== paper, own_predictive(S, Ctx, J)
    ->  Leaf = copy(J), CM = 0
    ;   ctx_nclasses(Ctx, 2),           % impure if its lowest and highest instances
        IH is msb(S),                   % differ in class: no operation on S to tell
        ctx_inst_bit(Ctx, IB),
        arg(I0, IB, B0), arg(IH, IB, BH),
        B0 =\= BH
    ->  (   ends_predictive(S, I0, IH, Ctx, J)
        ->  Leaf = copy(J), CM = 0
        ;   Leaf = node, CM = 0
        )
    ;   ctx_class_pos(Ctx, CP),
        ctx_class_nbits(Ctx, CNB),
        arg(I0, CP, P0), arg(P0, CNB, NB0),
        Others is S /\ NB0,            % the instances not in I0's class
        child_leaf_(S, I0, Others, Ctx, Leaf, CM)
    ).

child_leaf_(S, I0, Others, Ctx, Leaf, CM) :-
    (   Others =:= 0
    ->  ctx_class_of(Ctx, CL),
        arg(I0, CL, K0),
        ctx_inst_bit(Ctx, IB),
        arg(I0, IB, CM),
        Leaf = class(K0)
    ;   predictive(S, I0, Others, Ctx, J)
    ->  Leaf = copy(J), CM = 0
    ;   Leaf = node, CM = 0
    ).

%!  own_predictive(+S, +Ctx, -Cell) is semidet.
%
%   Every instance of S keeps the cell's own label (Cell is the target cell).
own_predictive(S, Ctx, Cell) :-
    ctx_cell(Ctx, Cell),
    ctx_ncells(Ctx, NCells),
    Cell =< NCells,
    ctx_pred_masks(Ctx, PM),            % first the lowest and highest instance: most
    I0 is lsb(S), arg(I0, PM, M0),      % subsets that fail fail there, without an
    M0 /\ (1 << Cell) =\= 0,           % operation on S
    IH is msb(S), arg(IH, PM, MH),
    MH /\ (1 << Cell) =\= 0,
    ctx_not_equal(Ctx, NotE),
    arg(Cell, NotE, NE),
    S /\ NE =:= 0.

%   the lowest cell J whose value equals the class on every instance of S (S impure;
%   I0 its lowest instance, Others those of S not in I0's class): the candidates are the cells
%   that do so on the lowest instance of every class in S (an instance's class is a
%   different label in each, so in views where most cells share one label, such as
%   `outside`, few cells survive), and on the highest instance of S and of Others (msb/1:
%   no operation on S), then checked on the rest: up to 6 of them each on all of S (one
%   operation on S a candidate, the lowest first; about two a child of n12c5, 12 cells),
%   more narrowed first by a few instances one at a time (two operations on S an
%   instance; grieco_mapk's 53 cells leave a dozen)
predictive(S, I0, Others, Ctx, J) :-
    ctx_pred_masks(Ctx, PM),
    arg(I0, PM, C00),
    C00 =\= 0,
    (   ctx_nclasses(Ctx, 2)            % one other class: its lowest instance
    ->  I1 is lsb(Others),
        arg(I1, PM, M1),
        C01 is C00 /\ M1
    ;   ctx_class_pos(Ctx, CP),
        ctx_class_nbits(Ctx, CNB),
        class_reps(Others, CP, CNB, PM, C00, C01)
    ),
    IH is msb(S), arg(IH, PM, MH),      % the highest instances: found in no time
    IO is msb(Others), arg(IO, PM, MO),
    C0 is C01 /\ MH /\ MO,
    C0 =\= 0,
    check_candidates(C0, S, I0, PM, Ctx, J).

%   ends_predictive(+S, +I0, +IH, +Ctx, -J): predictive/6 for a subset whose lowest and
%   highest instances, I0 and IH, differ in class (a cell of two classes: they are a
%   representative of each)
ends_predictive(S, I0, IH, Ctx, J) :-
    ctx_pred_masks(Ctx, PM),
    arg(I0, PM, M0), arg(IH, PM, MH),
    C0 is M0 /\ MH,
    C0 =\= 0,
    check_candidates(C0, S, I0, PM, Ctx, J).

%   the lowest cell of the candidates C0 that equals the class on every instance of S
check_candidates(C0, S, I0, PM, Ctx, J) :-
    ctx_not_equal(Ctx, NotE),
    (   C0 /\ (C0 - 1) =:= 0
    ->  J is lsb(C0),
        arg(J, NotE, NE),
        S /\ NE =:= 0
    ;   popcount(C0) =< 6               % few candidates: each checked on S at once
    ->  first_predictive(C0, S, NotE, J)
    ;   Rest0 is S xor (1 << I0),
        narrow(Rest0, PM, 16, C0, C, Rest),
        C > 0,
        (   Rest =:= 0
        ->  J is lsb(C)
        ;   first_predictive(C, Rest, NotE, J)
        )
    ).

%   narrow(+Rest0, +PM, +N, +C0, -C, -Rest): C0 and the masks of up to N more instances
%   (the lowest of Rest0), while more than one candidate is left; Rest the instances
%   not used
narrow(Rest0, PM, N, C0, C, Rest) :-
    (   ( Rest0 =:= 0 ; N =:= 0 ; C0 /\ (C0 - 1) =:= 0 )
    ->  C = C0, Rest = Rest0
    ;   I is lsb(Rest0),
        arg(I, PM, M),
        C1 is C0 /\ M,
        Rest1 is Rest0 xor (1 << I),
        N1 is N - 1,
        narrow(Rest1, PM, N1, C1, C, Rest)
    ).

%   class_reps(+Others, +CP, +CNB, +PM, +C0, -C): C0 and the masks of the lowest
%   instance of every class in Others (the instances of the classes not yet
%   represented); fails once no candidate is left
class_reps(Others, CP, CNB, PM, C0, C) :-
    (   Others =:= 0
    ->  C = C0
    ;   I is lsb(Others),
        arg(I, PM, M),
        C1 is C0 /\ M,
        C1 =\= 0,
        arg(I, CP, P), arg(P, CNB, NB),
        Others1 is Others /\ NB,
        class_reps(Others1, CP, CNB, PM, C1, C)
    ).

first_predictive(Cand, S, NotE, J) :-
    Cand =\= 0,
    J0 is lsb(Cand),
    arg(J0, NotE, NE),
    (   S /\ NE =:= 0
    ->  J = J0
    ;   Cand1 is Cand xor (1 << J0),
        first_predictive(Cand1, S, NotE, J)
    ).

%!  scratch_kids(+J, +NAttrs, +S, +SC, +SkipDrop, +Ctx, -KL, -CL) is det.
%
%   The children (KL) and candidates (CL, `none` for none) of S for the attributes
%   J..NAttrs computed from nothing. SkipDrop is Skip-Drop, attribute bitmasks (J at
%   bit J): a skipped attribute is no candidate, a dropped one has `failed` children.
scratch_kids(J, NAttrs, S, SC, SD, Ctx, KL, CL) :-
    scratch_kids(J, NAttrs, S, SC, SD, Ctx, KL, CL, _).

%!  scratch_kids(+J, +NAttrs, +S, +SC, +SkipDrop, +Ctx, -KL, -CL, -LCL) is det.
%
%   scratch_kids/8, and LCL, for each candidate of CL, lc(NClasses, LC, Counts): the
%   classes its leaves cover and the counts of its utility (kid_candidate/7), what a
%   split state keeps of it (tree_reuse:node_kids/7; `none` for no candidate).
scratch_kids(J, NAttrs, S, SC, SD, Ctx, KL, CL, LCL) :-
    (   J > NAttrs
    ->  KL = [], CL = [], LCL = []
    ;   SD = Skip-Drop,
        (   Drop /\ (1 << J) =\= 0
        ->  L = failed, C = none, LCI = none
        ;   ctx_attrs(Ctx, Attrs),
            arg(J, Attrs, VB),
            all_children(VB, S, SC, Ctx, L),
            (   Skip /\ (1 << J) =\= 0
            ->  C = none, LCI = none
            ;   kid_candidate(L, J, SC, Ctx, C, LC, Counts),
                ctx_nclasses(Ctx, NC),
                LCI = lc(NC, LC, Counts)
            )
        ),
        KL = [L|KL1], CL = [C|CL1], LCL = [LCI|LCL1],
        J1 is J + 1,
        scratch_kids(J1, NAttrs, S, SC, SD, Ctx, KL1, CL1, LCL1)
    ).

%!  kid_candidate(+Children, +J, +SC, +Ctx, -Cand) is det.
%
%   Cand is NU-cand(J, Branches, Other) (NU = -U) for an attribute with two or more
%   children, else `none`.
kid_candidate(Children, J, SC, Ctx, C) :-
    kid_candidate(Children, J, SC, Ctx, C, _).

%!  kid_candidate(+Children, +J, +SC, +Ctx, -Cand, -LC) is det.
%
%   kid_candidate/5, and LC the classes its leaf children cover (class bits; 0 for
%   `none`): only these count in its utility (utility/7).
kid_candidate(Children, J, SC, Ctx, C, LC) :-
    kid_candidate(Children, J, SC, Ctx, C, LC, _).

%!  kid_candidate(+Children, +J, +SC, +Ctx, -Cand, -LC, -Counts) is det.
%
%   kid_candidate/6, and Counts the terms of its utility: a list of Bit-KP-N, for
%   every class of LC (Bit its class bit, lowest first) the leaves (K + P) and the
%   non-leaf children (N) that cover it, formula (2), so that a change of N alone can
%   be made to the utility without it summed again (tree_reuse's split states); `none`
%   with many classes (many_classes/1: summed otherwise, no counts kept).
kid_candidate(Children, J, SC, Ctx, C, LC, Counts) :-
    (   Children = [_, _|_]
    ->  aggregate_other(Children, Branches, Other),
        utility(Branches, Other, SC, Ctx, U, LC, Counts),
        NU is -U,
        C = NU-cand(J, Branches, Other)
    ;   C = none, LC = 0, Counts = []
    ).

%!  all_children(+VB, +S, +SC, +Ctx, -Children) is det.
%
%   ch(V, Sv, Leaf, CM) for every value V of the attribute (Value-Bits list VB) on S, in
%   value order; one child ch(V, S, node, 0) for an attribute with a single value on S.
all_children([], _, _, _, []).
all_children([V-B|T], S, SC, Ctx, L) :-
    Sv is S /\ B,
    (   Sv =:= 0
    ->  all_children(T, S, SC, Ctx, L)
    ;   Sv =:= S
    ->  L = [ch(V, Sv, node, 0)]
    ;   child_leaf(Sv, SC, Ctx, Leaf, CM),
        L = [ch(V, Sv, Leaf, CM)|L1],
        all_children(T, S, SC, Ctx, L1)
    ).

%!  node_reps(+S, +Ctx, -Reps, -NClasses) is det.
%
%   The lowest instance of every class of S (in instance order) and how many classes S
%   has: what a node at R = 1 needs of its classes (conflict_pruned/3, candidates_in/8),
%   found a class at a time by the instances' class complements.
node_reps(S, Ctx, Reps, N) :-
    ctx_class_pos(Ctx, CP),
    ctx_class_nbits(Ctx, CNB),
    node_reps_(S, CP, CNB, Reps, 0, N).

node_reps_(S, CP, CNB, Reps, N0, N) :-
    (   S =:= 0
    ->  Reps = [], N = N0
    ;   I is lsb(S),
        arg(I, CP, P), arg(P, CNB, NB),
        S1 is S /\ NB,
        Reps = [I|Reps1],
        N1 is N0 + 1,
        node_reps_(S1, CP, CNB, Reps1, N1, N)
    ).

%!  candidates_in(+Allowed, +S, +NClasses, +R, +Ctx, -Cands, +Open0, -Open) is det.
%
%   The candidates at R = 1 for the attributes in Allowed (attribute J at bit 4J); Open
%   adds those that were not ruled out (all children leaves, or a single value on S).
%   A candidate is NU-leaves(J, Children): at R = 1 every child is a leaf, so the leaves
%   cover every class of S and none is covered by a non-leaf (K + P > 0, N = 0 for
%   each): U, formula (2), is the number of classes of S for every candidate, and the
%   candidates keep their order (by index, or rank) without it being computed. The
%   `other` group of a candidate is made only if it is tried (leaves_candidate/2).
%   Without a rank the first candidate is the one tried, and it gives a tree (its
%   children are leaves): the scan stops there, Open adding the attributes not scanned
%   (a superset of the open ones, which an update tries again: the same trees).
candidates_in(Allowed, S, NClasses, R, Ctx, Cands, Open0, Open) :-
    NU is -NClasses,
    (   ctx_rank(Ctx, none) -> First = true ; First = false ),
    candidates_in(Allowed, S, [], R, Ctx, NU-First, Cands, Open0, Open).  % SC: unused

candidates_in(Allowed, S, SC, R, Ctx, NUF, Cands, Open0, Open) :-
    (   Allowed =:= 0
    ->  Cands = [], Open = Open0
    ;   J is lsb(Allowed) >> 2,
        JBit is 1 << (4 * J),
        ctx_attrs(Ctx, Attrs),
        arg(J, Attrs, VB),
        Allowed1 is Allowed xor JBit,
        (   split_children(VB, S, SC, R, Ctx, Children)
        ->  Open1 is Open0 \/ JBit,
            (   Children = [_, _|_]
            ->  NUF = NU-First,
                Cands = [NU-leaves(J, Children)|Cands1]
            ;   First = false, Cands = Cands1
            )
        ;   First = false, Open1 = Open0, Cands = Cands1
        ),
        (   First == true
        ->  Cands1 = [], Open is Open1 \/ Allowed1
        ;   candidates_in(Allowed1, S, SC, R, Ctx, NUF, Cands1, Open1, Open)
        )
    ).

%!  leaves_candidate(+Cand0, -Cand) is det.
%
%   cand(J, Branches, Other) of a candidate of candidates_in/8, or of one kept in a
%   split state (kids(J, Children, Other), tree_reuse:node_kids/7: the branches are
%   the children but those of Other's leaf); a cand/3 stays.
leaves_candidate(leaves(J, Children), C) =>
    aggregate_other(Children, Branches, Other),
    C = cand(J, Branches, Other).
leaves_candidate(kids(J, Children, Other), C) =>     % kept (tree_reuse:node_kids/7)
    (   Other = ch(_, _, Leaf, _)
    ->  exclude(has_leaf(Leaf), Children, Branches)
    ;   Branches = Children
    ),
    C = cand(J, Branches, Other).
leaves_candidate(C0, C) =>
    C = C0.

%!  conflict_pruned(+SC, +Ctx, -Pruned) is det.
%
%   At remaining depth 1 every child must be a leaf. Two instances of different classes
%   with no common predictive cell can share no leaf, so no attribute on which they
%   agree can split this node: Pruned is the bitmask of those attributes (J at bit 4J),
%   over pairs of Reps, the lowest instances of every class (node_reps/4; the order
%   changes nothing, the pairs being symmetric).
%   With many classes the pairs are not all tried: an attribute is pruned if two
%   representatives sharing its value conflict, so the representatives are grouped by
%   value, an attribute at a time, and a group is searched only until one conflicting
%   pair is found (the same mask; work no longer classes squared where the values differ).
conflict_pruned(Reps, Ctx, Pruned) :-
    ctx_pred_masks(Ctx, PM),
    ctx_instances(Ctx, IMs),
    ctx_nattrs(Ctx, NAttrs),
    ctx_ones(Ctx, Ones),
    (   ctx_many(Ctx, true),
        many_classes(Many),
        longer_than(Reps, Many)
    ->  ctx_ncells(Ctx, NCells),
        grouped_pruned(0, NAttrs, NCells, Reps, PM, IMs, 0, Pruned)
    ;   ctx_masks(Ctx, MAs),
        conflict_pairs(Reps, PM, IMs, MAs, NAttrs, -1, T, 0-0, E0-B),
        ctx_spread(Ctx, Spread),
        bits_nibbles(Spread, B, E0, E),
        Pruned is (Ones /\ \ T) \/ E
    ).

%!  highest_pruned(+S, +Reps, +Ctx, +Pruned0, -Pruned) is det.
%
%   Pruned0 (conflict_pruned/3) and the attributes pruned by the pairs of the highest
%   instances of S's two classes with the other class's lowest and highest (for a cell
%   of two classes, whose conflict_pruned/3 has one pair; the highest are found by
%   msb/1, with two operations on S). Any conflicting pair of instances of different
%   classes prunes the attributes on which they agree: more pairs, fewer attributes
%   tried at remaining depth 1 (grieco_mapk: 53 tried with two leaf tests each), the
%   same first one that gives leaves.
highest_pruned(S, Reps, Ctx, P0, P) :-
    (   Reps = [A, B],
        ctx_nclasses(Ctx, 2)
    ->  ctx_class_pos(Ctx, CP),
        ctx_class_nbits(Ctx, CNB),
        arg(A, CP, PA), arg(PA, CNB, NBA),
        Others is S /\ NBA,            % B's class
        HB is msb(Others),
        HA is msb(S xor Others),
        ctx_pred_masks(Ctx, PM),
        ctx_instances(Ctx, IMs),
        ctx_masks(Ctx, MAs),
        ctx_nattrs(Ctx, NA),
        ctx_ones(Ctx, Ones),
        foldl(pair_pruned(PM, IMs, MAs, NA), [A-HB, HA-B, HA-HB], -1-(0-0), T-(E0-Bits)),
        ctx_spread(Ctx, Spread),
        bits_nibbles(Spread, Bits, E0, E),
        P is P0 \/ (Ones /\ \ T) \/ E
    ;   P = P0
    ).

pair_pruned(PM, IMs, MAs, NA, X-Y, T0-E0, T-E) :-
    arg(X, PM, MX), arg(Y, PM, MY),
    (   X =\= Y, MX /\ MY =:= 0
    ->  arg(X, IMs, IX), arg(Y, IMs, IY),
        pair_agree(X-IX, Y-IY, MAs, NA, T0, T, E0, E)
    ;   T = T0, E = E0
    ).

longer_than(L, N) :-
    length(Prefix, N),
    append(Prefix, [_|_], L),
    !.

%   grouped_pruned(+J, +NAttrs, +NCells, +Reps, +PM, +IMs, +P0, -P): attributes J + 1 ..
%   NAttrs (cells, then the action, which agrees only where it is not `none`)
grouped_pruned(J0, NAttrs, NCells, Reps, PM, IMs, P0, P) :-
    J is J0 + 1,
    (   J > NAttrs
    ->  P = P0
    ;   findall(V-I, ( member(I, Reps), arg(I, IMs, IM), attr_value(J, NCells, IM, V) ),
                Pairs),
        keysort(Pairs, Sorted),
        group_pairs_by_key(Sorted, Groups),
        (   member(_-Is, Groups), Is = [_, _|_], conflicting_pair(Is, PM)
        ->  P1 is P0 \/ (1 << (4 * J))
        ;   P1 = P0
        ),
        grouped_pruned(J, NAttrs, NCells, Reps, PM, IMs, P1, P)
    ).

attr_value(J, NCells, im(A, _, P), V) :-
    (   J =< NCells -> arg(J, P, V) ; A \== none, V = A ).

conflicting_pair([X|Xs], PM) :-
    arg(X, PM, MX),
    (   member(Y, Xs), arg(Y, PM, MY), MX /\ MY =:= 0
    ->  true
    ;   conflicting_pair(Xs, PM)
    ).

%   conflict_pairs(+Reps, +PM, +IMs, +MAs, +NA, +T0, -T, +E0-B0, -E-B): over the
%   conflicting pairs, T the AND of the nibble masks of their packed percepts'
%   differences (a cell agrees where its nibble in T is 0: the union of the agreeing
%   cells is Ones /\ \ T, one operation at the end instead of one a pair), E the union
%   of the action's nibble where their actions agree, and B the union of the cells on
%   which the pairs without packed percepts agree, bit j for cell j (bits_nibbles/3
%   makes it nibbles once, at the end)
conflict_pairs([], _, _, _, _, T, T, EB, EB).
conflict_pairs([X|Xs], PM, IMs, MAs, NA, T0, T, EB0, EB) :-
    arg(X, PM, MX),
    arg(X, IMs, IX),
    conflicts_with(Xs, X-IX, MX, PM, IMs, MAs, NA, T0, T1, EB0, EB1),
    conflict_pairs(Xs, PM, IMs, MAs, NA, T1, T, EB1, EB).

conflicts_with([], _, _, _, _, _, _, T, T, EB, EB).
conflicts_with([Y|Ys], XI, MX, PM, IMs, MAs, NA, T0, T, EB0, EB) :-
    arg(Y, PM, MY),
    (   MX /\ MY =:= 0
    ->  arg(Y, IMs, IY),
        pair_agree(XI, Y-IY, MAs, NA, T0, T1, EB0, EB1)
    ;   T1 = T0, EB1 = EB0
    ),
    conflicts_with(Ys, XI, MX, PM, IMs, MAs, NA, T1, T, EB1, EB).

%   the attributes on which two instances X and Y agree: cells with the same label,
%   found with a few operations on the packed percepts (a nibble is zero in their xor),
%   or, where one is not packed (more than 15 labels), from the cells each label holds
%   in both (their Label-Bits lists, a few words a label where a walk of the percepts
%   compared every cell: 99% of an update's time in ObstructedMaze's 970 cells), and
%   the action (none in a plain sample set, which has no action)
pair_agree(X-im(AX, CX, _), Y-im(AY, CY, _), MAs, NA, T0, T, E0-B0, E-B) :-
    (   CX \== none, CY \== none
    ->  Z is CX xor CY,
        Z1 is Z \/ (Z >> 1),
        T is T0 /\ (Z1 \/ (Z1 >> 2)),
        B = B0
    ;   arg(X, MAs, LX), arg(Y, MAs, LY),
        common_bits(LX, LY, B0, B),
        T = T0
    ),
    (   AX == AY, AX \== none -> E is E0 \/ (1 << (4 * NA)) ; E = E0 ).

%   common_bits(+LBs1, +LBs2, +B0, -B): B0 with the cells that hold the same label in
%   both Label-Bits lists (each in label order)
common_bits([], _, B, B) :- !.
common_bits(_, [], B, B) :- !.
common_bits([L1-B1|T1], [L2-B2|T2], B0, B) :-
    (   L1 == L2                        % the same labels mostly: no compare/3
    ->  B3 is B0 \/ (B1 /\ B2),
        common_bits(T1, T2, B3, B)
    ;   L1 @< L2
    ->  common_bits(T1, [L2-B2|T2], B0, B)
    ;   common_bits([L1-B1|T1], T2, B0, B)
    ).

%   bits_nibbles(+Spread, +B, +E0, -E): E0 with bit 4j set for every bit j of B, a mask
%   of cells 1..ncells (Spread: spread_steps/2 of the cells' nibble_steps/2)
bits_nibbles(Spread, B, E0, E) :-
    (   B =:= 0
    ->  E = E0
    ;   foldl(spread_step, Spread, B, N),
        E is E0 \/ N
    ).

spread_step(S-M, X0, X) :-
    X is (X0 \/ (X0 << S)) /\ M.

%!  spread_steps(+Steps, -Spread) is det.
%
%   The steps that undo tree_index's compress Steps (nibbles_bits/3), last first: each
%   moves the upper half of every field S bits up and keeps the fields of the step
%   before (the first step's: bit 0 of every nibble).
spread_steps([], []).
spread_steps([S1-M1|Steps], Spread) :-
    foldl([_-M, L0, L1]>>(L1 is max(L0, msb(M) + 1)), [S1-M1|Steps], 0, L),
    L4 is 4 * (L + 1),                  % every nibble the masks' cells can reach
    Nib is ((1 << L4) - 1) // 15,
    spread_pairs([S1-M1|Steps], Nib, [], Spread).

spread_pairs([], _, Spread, Spread).
spread_pairs([S-M|Steps], Pre, Acc, Spread) :-
    spread_pairs(Steps, M, [S-Pre|Acc], Spread).

%   split_children(+VB, +S, +SC, +R, +Ctx, -Children): ch(V, Sv, Leaf, CM) in value
%   order; [] at once for an attribute with a single value on S; fails at R = 1 on the
%   first non-leaf child (the attribute cannot give a tree within the depth)
split_children([], _, _, _, _, []).
split_children([V-B|T], S, SC, R, Ctx, Children) :-
    Sv is S /\ B,
    (   Sv =:= 0
    ->  split_children(T, S, SC, R, Ctx, Children)
    ;   Sv =:= S
    ->  Children = []
    ;   child_leaf(Sv, SC, Ctx, Leaf, Bit),
        (   R =:= 1, Leaf == node
        ->  fail
        ;   Children = [ch(V, Sv, Leaf, Bit)|Children1],
            split_children(T, S, SC, R, Ctx, Children1)
        )
    ).

%   aggregate_other(+Children, -Branches, -Other): Other is none or
%   ch(other, SvUnion, Leaf, CM), the group of identical leaves merged (CM their union)
aggregate_other(Children, Branches, Other) :-
    leaf_keyed(Children, LeafKeyed),
    (   LeafKeyed = [_, _|_]
    ->  keysort(LeafKeyed, Sorted),
        (   same_adjacent(Sorted)
        ->  group_pairs_by_key(Sorted, Groups),
            best_group(Groups, none, Best)
        ;   Best = none                 % every leaf differs: no group
        )
    ;   Best = none
    ),
    (   Best = g(_, _, _, Leaf, Members)
    ->  exclude(has_leaf(Leaf), Children, Branches),   % the group: the kids with Leaf
        or_members(Members, 0, SvU, 0, CM),
        Other = ch(other, SvU, Leaf, CM)
    ;   Branches = Children,
        Other = none
    ).

same_adjacent([K-_|T]) :-
    T = [K1-_|_],
    (   K == K1 -> true ; same_adjacent(T) ).

leaf_keyed([], []).
leaf_keyed([Ch|T], L) :-
    Ch = ch(_, _, Leaf, _),
    (   Leaf == node -> L = L1 ; L = [Leaf-Ch|L1] ),
    leaf_keyed(T, L1).

or_members([], S, S, CM, CM).
or_members([ch(_, Sv, _, C)|T], S0, S, CM0, CM) :-
    S1 is S0 \/ Sv, CM1 is CM0 \/ C,
    or_members(T, S1, S, CM1, CM).

has_leaf(Leaf, ch(_, _, L, _)) :-
    L == Leaf.

%   the largest group (values), then most instances, then smallest first value
best_group([], Best, Best).
best_group([Leaf-Members|Gs], Best0, Best) :-
    (   Members = [ch(V1, _, _, _), _|_]
    ->  length(Members, N),
        members_size(Members, 0, Inst),
        G = g(N, Inst, V1, Leaf, Members),
        (   Best0 == none -> Best1 = G
        ;   better_group(G, Best0) -> Best1 = G
        ;   Best1 = Best0
        )
    ;   Best1 = Best0
    ),
    best_group(Gs, Best1, Best).

members_size([], N, N).
members_size([ch(_, Sv, _, _)|T], N0, N) :-
    N1 is N0 + popcount(Sv),
    members_size(T, N1, N).

better_group(g(N, I, V, _, _), g(N0, I0, V0, _, _)) :-
    (   N > N0 -> true
    ;   N =:= N0, I > I0 -> true
    ;   N =:= N0, I =:= I0, V @< V0
    ).

%   utility(+Branches, +Other, +SC, +Ctx, -U, -LC, -Counts): formula (2) on the
%   aggregated children; Counts as kid_candidate/7 gives them.
%   Only classes some leaf child covers (LC) contribute; a class covered by non-leaf
%   children only adds 0. K_k + P_k counts the leaves whose class mask has k, N_k the
%   non-leaf children covering k (their masks computed here, over LC only).
%   With many classes (many_classes/1) the masks are found from the kids' instances and
%   U is summed over the classes the masks hold (sparse_utilities/2), not by a pass over
%   the kids per class.
utility(Branches, Other, SC, Ctx, U, LC, Counts) :-
    (   Other == none -> Kids = Branches ; Kids = [Other|Branches] ),
    ctx_many(Ctx, Many),
    (   Many == false
    ->  Cov = SC
    ;   ctx_class_pos(Ctx, CP),
        ctx_class_nbits(Ctx, CNB),
        ctx_inst_bit(Ctx, IB),
        Cov = inst(CP, CNB, IB)
    ),
    leaf_masks(Kids, Cov, 0, LC, Masks),
    (   LC =:= 0
    ->  U = 0, Counts = []
    ;   node_masks(Masks, Cov, LC, Masks1),
        (   Many == false
        ->  class_utilities(LC, Masks1, 0, 1, U, Counts)
        ;   sparse_utilities(Masks1, U),
            Counts = none
        )
    ).

%   the kids as l(CM) (a leaf, CM its classes) or n(Sv) (a non-leaf); LC the union of
%   the leaves' classes
leaf_masks([], _, LC, LC, []).
leaf_masks([ch(_, Sv, Leaf, CM0)|T], SC, LC0, LC, [M|Ms]) :-
    (   Leaf == node -> M = n(Sv), LC1 = LC0
    ;   Leaf = class(_) -> M = l(CM0), LC1 is LC0 \/ CM0
    ;   kid_coverage(SC, Sv, CM), M = l(CM), LC1 is LC0 \/ CM
    ),
    leaf_masks(T, SC, LC1, LC, Ms).

%   n(Sv) replaced by n(CM), CM over the classes in LC only
node_masks([], _, _, []).
node_masks([M0|T], SC, LC, [M|Ms]) :-
    (   M0 = n(Sv)
    ->  kid_coverage_in(SC, Sv, LC, NM), M = n(NM)
    ;   M = M0
    ),
    node_masks(T, SC, LC, Ms).

%   the class mask of a kid's instances Sv: by a scan of the node's classes SC, or
%   (inst(CP, CNB, IB): many classes) from the instances
kid_coverage(inst(CP, CNB, IB), Sv, CM) :- !,
    instance_coverage(Sv, CP, CNB, IB, 0, CM).
kid_coverage(SC, Sv, CM) :-
    coverage(SC, Sv, 0, CM).

kid_coverage_in(inst(CP, CNB, IB), Sv, LC, CM) :- !,
    instance_coverage(Sv, CP, CNB, IB, 0, CM0),
    CM is CM0 /\ LC.
kid_coverage_in(SC, Sv, LC, CM) :-
    coverage_in(SC, Sv, LC, 0, CM).

coverage([], _, Cov, Cov).
coverage([c(_, B, Bit)|T], S, Cov0, Cov) :-
    (   S /\ B =:= 0 -> Cov1 = Cov0 ; Cov1 is Cov0 \/ Bit ),
    coverage(T, S, Cov1, Cov).

coverage_in([], _, _, Cov, Cov).
coverage_in([c(_, B, Bit)|T], S, LC, Cov0, Cov) :-
    (   Bit /\ LC =:= 0 -> Cov1 = Cov0
    ;   S /\ B =:= 0 -> Cov1 = Cov0
    ;   Cov1 is Cov0 \/ Bit
    ),
    coverage_in(T, S, LC, Cov1, Cov).

%   class_utilities(+LC, +Masks, +Num0, +Den0, -U, -Counts): U is Num0/Den0 plus K + P
%   over K + P + N for every class of LC (Counts: their Bit-KP-N), summed as a fraction of integers over the least
%   common denominator and made a rational once (the same exact value as a sum of
%   rationals, which normalises at every step: the cost of the utility)
class_utilities(LC, Masks, Num0, Den0, U, Counts) :-
    (   LC =:= 0
    ->  U is Num0 rdiv Den0,
        Counts = []
    ;   Bit is 1 << lsb(LC),
        kpn(Masks, Bit, 0, KP, 0, N),
        KPN is KP + N,
        Den is lcm(Den0, KPN),
        Num is Num0 * (Den // Den0) + KP * (Den // KPN),
        LC1 is LC xor Bit,
        Counts = [Bit-KP-N|Counts1],
        class_utilities(LC1, Masks, Num, Den, U, Counts1)
    ).

%   sparse_utilities(+Masks, -U): the sum class_utilities/5 makes, from the classes the
%   masks hold: every class bit of a leaf mask counts for K + P, of a non-leaf's for N
%   (every class of a non-leaf's mask is in a leaf's: node_masks/4), the pairs sorted
%   by class. The sum of exact fractions is the same in any order.
sparse_utilities(Masks, U) :-
    foldl(mask_keys, Masks, Keys, []),
    msort(Keys, Sorted),
    class_runs(Sorted, 0, U).

%   2 * position for a leaf's class, 2 * position + 1 for a non-leaf's
mask_keys(l(CM), K0, K) :- bit_keys(CM, 0, K0, K).
mask_keys(n(CM), K0, K) :- bit_keys(CM, 1, K0, K).

bit_keys(M, Odd, K0, K) :-
    (   M =:= 0
    ->  K0 = K
    ;   P is lsb(M),
        Key is 2 * P + Odd,
        K0 = [Key|K1],
        M1 is M xor (1 << P),
        bit_keys(M1, Odd, K1, K)
    ).

class_runs([], U, U).
class_runs([Key|Keys], U0, U) :-
    P is Key >> 1,
    run_counts([Key|Keys], P, 0, KP, 0, N, Rest),
    U1 is U0 + KP rdiv (KP + N),
    class_runs(Rest, U1, U).

run_counts([], _, KP, KP, N, N, []).
run_counts([Key|Keys], P, KP0, KP, N0, N, Rest) :-
    (   Key >> 1 =:= P
    ->  (   Key /\ 1 =:= 0
        ->  KP1 is KP0 + 1, N1 = N0
        ;   KP1 = KP0, N1 is N0 + 1
        ),
        run_counts(Keys, P, KP1, KP, N1, N, Rest)
    ;   KP = KP0, N = N0, Rest = [Key|Keys]
    ).

%   K + P and N for the class with bit Bit
kpn([], _, KP, KP, N, N).
kpn([M|T], Bit, KP0, KP, N0, N) :-
    (   M = l(CM)
    ->  N1 = N0, ( CM /\ Bit =:= 0 -> KP1 = KP0 ; KP1 is KP0 + 1 )
    ;   M = n(CM),
        KP1 = KP0, ( CM /\ Bit =:= 0 -> N1 = N0 ; N1 is N0 + 1 )
    ),
    kpn(T, Bit, KP1, KP, N1, N).

%!  value_bits_from(+V, +VB0, -Bits, -VB) is semidet.
%
%   The Bits of value V in the Value-Bits list VB0, VB the pairs after it: values looked
%   up in value order walk the list once (a memberchk/2 each would be values x values).
%   Fails if V is not in VB0.
value_bits_from(V, [W-B|T], Bits, VB) :-
    (   W == V
    ->  Bits = B, VB = T
    ;   value_bits_from(V, T, Bits, VB)
    ).

%!  attr_name(+J, +Ctx, -Attr) is det.
%
%   The attribute with index J as it appears in a tree: cell(J), or `action`.
attr_name(J, Ctx, Attr) :-
    ctx_ncells(Ctx, NCells),
    (   J =< NCells -> Attr = cell(J) ; Attr = action ).

%!  searched_depth(+Tree, -Depth:integer) is det.
%
%   The tests on the longest path of a tree as its search made it (a guarded leaf,
%   guard/2, stands for its leaf: its tests are no split of the search).
searched_depth(split(_, Bs, OT), D) =>
    foldl(branch_depth, Bs, 0, D0),
    searched_depth(OT, D1),
    D is max(D0, D1) + 1.
searched_depth(_, D) =>
    D = 0.

branch_depth(_-T, D0, D) :-
    searched_depth(T, D1),
    D is max(D0, D1).
