/*  LEAD1 world-model learner: BuildTree, the search for one cell's tree.
*/
:- module(tree_search,
          [ learn_cell/7,               % +Ix, +Tag, +Cell, +Opts, +Delta, +St, -Outcome
            action_fallback/8,          % +Ix, +Tag, +Cell, +Opts, +Delta, +St, +Old, -Out
            search_orders/1,            % -Orders
            check_search_order/1,       % +Order
            new_counter/1,              % -St
            st_nodes/2,                 % +St, -Nodes
            st_hits/2,                  % +St, -CacheHits
            rows_tree/3,                % +Rows, +Options, -Tree
            rows_utilities/2            % +Rows, -Ranking
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(option)).
:- use_module(library(error)).
:- use_module(library(gensym)).
:- use_module(library(yall)).
:- use_module(library(pairs)).
:- use_module(library(record)).
:- use_module(tree_index).
:- use_module(library(assoc)).
:- use_module(tree_node).
:- use_module(tree_reuse).
:- use_module(tree_bound).
:- use_module('../record_arg').
:- set_prolog_flag(optimise, true).   % arithmetic compiled inline (this file only)

/** <module> BuildTree: the search for one cell's tree

BuildTree, as docs/reconstruction.md#the-learner fixes it: (1) one class -> class leaf;
(2) else the lowest-index cell whose value equals the class on every instance -> copy leaf
(the action is never predictive); (3) else at MaxDepth -> failure; (4) else, for every
attribute taking two or more values, split, aggregate into `other` the largest group
(then: most instances, then smallest first value) of two or more values whose children
would be identical leaves, rank by utility U (formula 2) on the aggregated children, best
first, ties by index (cells 1..n, then the action), and try each in turn: every non-leaf
child is built one level deeper, a failing child moves on to the next attribute.

The search orders (option search/1) are described in tree.pl's header. A node's leaf and
candidates are computed by tree_node; the answers and rankings that stay true across
rebuilds are looked up in and recorded to tree_reuse. A tree's search is bounded by its
node budget and time limit (a mutable counter, `st` below).
*/

%   the search's mutable counter: nodes expanded, cache hits, nodes left (or inf), and
%   the deadline (or inf); fields read with st_<field>/2, compiled to arg/3 (record_arg)
:- record st(nodes=0, hits=0, left=inf, deadline=inf).

goal_expansion(G, E) :- record_arg_expansion(G, E).

%!  search_orders(-Orders:list(atom)) is det.
%
%   The search orders, the one list: `paper`, `shallowest`, `shallowest_plain` and
%   `relative` (tree.pl runs it as `shallowest` searches for some cells). Python's
%   lead1.model.world_model.SEARCHES is tested to be the same list.
search_orders([paper, shallowest, shallowest_plain, relative]).

%!  check_search_order(+Order) is det.
%
%   Order is one of search_orders/1; else a domain_error(search_order, Order).
check_search_order(V) :-
    search_orders(Orders),
    (   memberchk(V, Orders)
    ->  true
    ;   domain_error(search_order, V)
    ).

%!  new_counter(-St) is det.
%
%   A fresh counter (no node expanded, no budget).
new_counter(St) :-
    default_st(St).

%!  learn_cell(+Ix, +Tag, +Cell, +Opts:dict, +Delta, +St, -Outcome) is det.
%
%   Search Cell's tree on the index Ix with the options Opts (search, max_depth,
%   node_budget, time_limit). Delta: the bits of the instances added since the cell was
%   last built (0 in a full build). Outcome is tree(T), `failed` (no tree within
%   MaxDepth), exhausted(nodes|time), or with max_depth `auto` tree(T, unproven(Why)):
%   a tree whose depth was not proved the smallest, the budget having run out (Why) in
%   a search at a smaller depth.
%
%   max_depth `auto`: the cell's smallest depth that has a consistent tree, up to the
%   number of attributes (the percept's cells and the action: a path that tests each
%   once). The tree is the one `max_depth(D)` gives for the first D that has one (in
%   the paper's order its search at MaxDepth D; in the `shallowest` orders, which deepen
%   by themselves, their search at any bound of at least D). It is found from below
%   and from above (auto_cell/3), not by deepening 1, 2, ... alone: the failing
%   searches below the smallest depth are the work (n12c5: deepening expands 87,663
%   nodes, the searches at MaxDepth 10, which give every cell a tree, 73). The node
%   budget and time limit are the cell's, all depths together (so with a budget, which
%   cells run out of it can differ from deepening's). A cell whose budget runs out
%   after a tree was found (at the bound, or at a depth above the smallest) keeps that
%   tree, marked unproven: the shallowest tree is what `auto` promises, and where
%   proving it is out of reach (remy_tumorigenesis: a depth-9 function over 35
%   variables) a budget gives a consistent tree instead of none. A cell whose budget
%   runs out (with a tree or none) also gets the greedy tree (out_of_budget/3) within
%   a budget of its own, kept, unproven, if it is shallower or the cell had none.
learn_cell(Ix, Tag, Cell, Opts, NewBit, St, Outcome) :-
    (   Opts.max_depth == auto
    ->  ix_nattrs(Ix, Cap),
        AOpts = Opts.put(_{exact_depth:true, max_depth:Cap}),
        cell_search_ctx(Ix, Tag, Cell, AOpts, NewBit, St, Ctx),
        auto_cell(Cap, p(Ix, Ctx, AOpts, St), Outcome)
    ;   learn_cell_at(Ix, Tag, Cell, Opts, NewBit, St, true, Outcome)
    ).

%!  action_fallback(+Ix, +Tag, +Cell, +Opts:dict, +Delta, +St, +Failed0-Old,
%!                  -Outcome) is det.
%
%   Where Cell has no consistent tree within MaxDepth (learn_cell/7 gave `failed`): for
%   each action, the shallowest tree of its instances within MaxDepth - 1, under a
%   split on the action at the root; an action whose instances have none has no branch
%   and so predicts `unknown`. One action whose outcome the percept does not hold (a
%   box's hidden content, shown by the toggle that opens it) then leaves the cell's
%   other actions predicted, where the whole cell's failure had made it predict nothing
%   (ObstructedMaze-2Dlh: the cell in front of the agent). Outcome is
%   partial(split(action, Branches, none), Failed) (Failed: the actions with no tree,
%   sorted), `failed` if no action has a tree, or exhausted(Why) if the budget ran out.
%   Failed0 and Old, a rebuild's: the actions that failed before (no more instances
%   can give them a tree, so they are not searched again) and the cell's tree as
%   searched (its branch of an action with no new instance in Delta is kept), or []
%   and `none`. A cell with a tree within MaxDepth never comes here, so its tree is
%   the same with the option or without.
action_fallback(Ix, Tag, Cell, Opts, Delta, St, Failed0-Old, Outcome) :-
    integer(Opts.max_depth), Opts.max_depth >= 2,
    cell_search_ctx(Ix, Tag, Cell, Opts, Delta, St, Ctx),
    ctx_nattrs(Ctx, AJ),
    attr_name(AJ, Ctx, action),
    !,
    ix_count(Ix, Count),
    All is (1 << (Count + 1)) - 2,
    ctx_attrs(Ctx, Attrs),
    arg(AJ, Attrs, VB),
    (   Old = split(action, OldBs, none) -> true ; OldBs = [] ),
    R is Opts.max_depth - 1,
    set_budget(St, Opts),
    catch(( foldl(action_branch(All, AJ, R, Delta, Failed0, OldBs, Ctx), VB,
                  []-[], Bs-Fs),
            Res = done ),
          lead1_budget(Why), Res = exhausted(Why)),
    (   Res = exhausted(_)
    ->  Outcome = Res
    ;   Bs == []
    ->  Outcome = failed
    ;   reverse(Bs, Branches),
        sort(Fs, Failed),
        Outcome = partial(split(action, Branches, none), Failed)
    ).
action_fallback(_, _, _, _, _, _, _, failed).

%   action_branch(+All, +AJ, +R, +Delta, +Failed0, +OldBs, +Ctx, +V-B, +Bs0-Fs0, -Bs-Fs):
%   the branch of action V (its instances All /\ B) added to Bs, or V to the failed Fs
action_branch(All, AJ, R, Delta, Failed0, OldBs, Ctx, V-B, Bs0-Fs0, Bs-Fs) :-
    Sv is All /\ B,
    (   Sv =:= 0
    ->  Bs = Bs0, Fs = Fs0
    ;   memberchk(V, Failed0)
    ->  Bs = Bs0, Fs = [V|Fs0]
    ;   Sv /\ Delta =:= 0, memberchk(V-T, OldBs)
    ->  Bs = [V-T|Bs0], Fs = Fs0
    ;   action_subtree(Sv, AJ-V, R, Ctx, Res),
        (   Res = tree(T)
        ->  Bs = [V-T|Bs0], Fs = Fs0
        ;   Bs = Bs0, Fs = [V|Fs0]
        )
    ).

%   action_subtree(+S, +Test, +R, +Ctx, -Res): the tree of the instances S below the
%   root's test Test (J-V), shallowest first within R tests: a leaf where the leaf rules
%   give one (guarded as any leaf), else tree(T) or fail
action_subtree(S, Test, R, Ctx, Res) :-
    ctx_node_classes(Ctx, S, SC),
    child_leaf(S, SC, Ctx, Leaf, _),
    (   Leaf \== node
    ->  guarded_leaf(Leaf, S, Ctx, T),
        Res = tree(T)
    ;   shallowest(1, R, S, [Test], Ctx, Res)
    ).

%   auto_cell(+Cap, +P, -Outcome): max_depth `auto`, P = p(Ix, Ctx, Opts, St) (the
%   cell's context made once, for every depth tried).
%   The search at one MaxDepth D (search_root/5 with exact_depth) gives a tree or fails,
%   and two facts let any D be tried in any order: the search is complete, so a failure
%   at D is one at every smaller depth; and a search at D whose tree has depth E gives
%   that same tree at every bound from E to D (by induction on the tree: the candidates
%   before the one taken fail at D - 1, so at E - 1; the one taken has children whose
%   trees have depth at most E - 1). So the smallest depth is bracketed: Lo, the
%   largest depth known to fail, and Hi, the depth of the tree found at the smallest
%   bound so far, whose tree is the answer once Hi = Lo + 1. The search at Cap (every
%   attribute) finds a tree of some depth Hi at the cost of its nodes, G. The failing
%   searches below the smallest depth cost more the nearer they come to it, the
%   successful ones above it more the nearer they come to it too: so the depths are
%   tried upwards from 1 (deepening, cheap while they fail fast) until those failures
%   have cost a few times G nodes (up_share/1), then downwards from Hi - 1 (up_cell/5,
%   down_cell/4). Which depths are tried changes the work, never the tree.
%   For a cell whose tree at Cap has depth 4 or more (at 3, only the cheap searches at
%   1 and 2 are left, and no bound is made), lower bounds spare the failing searches
%   (bounded_cell/4): no search runs below the sensitivity bound L0
%   (tree_bound:depth_bound/4: from the instances that differ at one attribute and not
%   in class, a bound every consistent tree meets, so every search below it fails), nor
%   below the hitting-set bound once that is made; if the tree at Cap has depth L0, or
%   the search at L0 finds one, no failing search runs at all. The
%   same bound on every subset (ctx `bound`, tree_bound:below_bound/4) fails a subset
%   that needs more tests than its remaining depth without a search of it (solve/5).
auto_cell(Cap, P, Outcome) :-
    auto_search(Cap, P, Outcome0),
    out_of_budget(Outcome0, P, Outcome).

auto_search(Cap, P, Outcome) :-
    probe_cell(Cap, P, true, Out, G),
    (   Out = tree(T)
    ->  searched_depth(T, Hi),
        up_share(K),
        Left is K * G,
        (   Hi >= 4                     % (at Hi = 3 only depths 1 and 2 are left, cheap
        ->  bounded_cell(Hi-Out, Left, P, Outcome)      % searches beside the bounds)
        ;   up_cell(0, Hi-Out, Left, P, Outcome)
        )
    ;   Outcome = Out
    ).

%   bounded_cell(+Hi-Best, +Left, +P, -Outcome): up_cell/5 from the cell's lower bound.
%   The sensitivity bound L0 comes first; the hitting-set bound, the dearer (about 1 ms
%   a cell on a 7-variable network, ten times the sensitivity bound), can only spare
%   the failing searches from L0 up, so where L0 is at most 2 the search at L0 (at
%   least 1: depth 0 is a leaf, tried before any search) runs first, and only if it
%   fails is the hitting-set bound made, for the depths above it (randomnet_n7k3: the
%   one cell that made it found a tree at L0 = 2, and its bound was 2). A search at a
%   depth of at most 2 is cheap beside that bound; a deeper one is not, and there the
%   hitting-set bound comes first, as it did before (n12c5, functions of 11 inputs).
bounded_cell(Hi-Best, Left, p(Ix, Ctx0, Opts, St), Outcome) :-
    depth_bound(Ix, Ctx0, L0, Sigs),
    set_bound_of_ctx(Sigs, Ctx0, Ctx1),
    P1 = p(Ix, Ctx1, Opts, St),
    (   L0 >= Hi - 1
    ->  Lo is max(0, min(L0, Hi) - 1),
        up_cell(Lo, Hi-Best, Left, P1, Outcome)
    ;   L0 =< 2
    ->  D0 is max(L0, 1),
        probe_cell(D0, P1, false, Out, N),
        (   Out == failed
        ->  Left1 is Left - N,
            hitting_up(D0, L0, Hi-Best, Left1, P1, Outcome)
        ;   Out = exhausted(Why)
        ->  unproven(Best, Why, Outcome)
        ;   Outcome = Out               % a tree at L0 (or 1), the smallest depth
        )
    ;   hitting_up(0, L0, Hi-Best, Left, P1, Outcome)
    ).

%   hitting_up(+Failed, +L0, +Hi-Best, +Left, +P, -Outcome): up_cell/5 above the depth
%   Failed (0: none failed yet) and the larger of the two bounds less one, the
%   hitting-set bound made now
hitting_up(Failed, L0, Hi-Best, Left, p(Ix, Ctx1, Opts, St), Outcome) :-
    hitting_bound(Ix, Ctx1, Hi, LH, Wits),
    set_hitting_of_ctx(Wits, Ctx1, Ctx),
    L is max(L0, LH),
    Lo is max(Failed, max(0, min(L, Hi) - 1)),
    up_cell(Lo, Hi-Best, Left, p(Ix, Ctx, Opts, St), Outcome).

%   the failing searches upwards may cost this many times the search at Cap (budding_yeast:
%   its cells 6 and 9 need depth 5, and fail at 1..4 within 1.3 times their G; at 1,
%   cell 9 would try 10, 9, ..., 5 from above: 12,000 nodes where deepening takes 2,500)
up_share(4).

%   probe_cell(+D, +P, +Budget, -Out, -Nodes): the search at MaxDepth D, the nodes it
%   expanded
probe_cell(D, p(Ix, Ctx0, Opts, St), Budget, Out, Nodes) :-
    st_nodes(St, N0),
    set_max_depth_of_ctx(D, Ctx0, Ctx),
    search_cell(Ix, Ctx, Opts.put(max_depth, D), St, Budget, Out),
    st_nodes(St, N1),
    Nodes is N1 - N0.

%   up_cell(+Lo, +Hi-Best, +Left, ...): depths Lo + 1, Lo + 2, ... while Left nodes of
%   failing searches remain
up_cell(Lo, Hi-Best, Left, P, Outcome) :-
    D is Lo + 1,
    (   D >= Hi
    ->  Outcome = Best
    ;   Left =< 0
    ->  down_cell(Lo, Hi-Best, P, Outcome)
    ;   probe_cell(D, P, false, Out, N),
        (   Out == failed
        ->  Left1 is Left - N,
            up_cell(D, Hi-Best, Left1, P, Outcome)
        ;   Out = exhausted(Why)
        ->  unproven(Best, Why, Outcome)
        ;   Outcome = Out               % a tree at D, none at D - 1
        )
    ).

%   down_cell(+Lo, +Hi-Best, ...): depths Hi - 1, then one less than the depth of each
%   tree found, until one fails or Lo + 1 is reached
down_cell(Lo, Hi-Best, P, Outcome) :-
    D is Hi - 1,
    (   D =< Lo
    ->  Outcome = Best
    ;   probe_cell(D, P, false, Out, _),
        (   Out = tree(T)
        ->  searched_depth(T, E),
            down_cell(Lo, E-Out, P, Outcome)
        ;   Out == failed
        ->  Outcome = Best
        ;   Out = exhausted(Why)
        ->  unproven(Best, Why, Outcome)
        ;   Outcome = Out
        )
    ).

%   unproven(+Best, +Why, -Outcome): the tree found, its depth not proved the smallest
unproven(tree(T), Why, tree(T, unproven(Why))).

%   out_of_budget(+Outcome0, +P, -Outcome): a cell whose budget ran out in auto_search/3
%   gets the greedy tree (greedy_tree/3) too, with a budget of its own (the cell's node
%   budget and time limit once more), and keeps the better of the two: no tree beside the
%   greedy one, or the unproven tree found beside it. Why: the search orders a node's
%   candidates by utility U (formula 2), which is 0 for every split of a subset none of
%   whose children is a leaf, and 80,000 states sampled from 2^35 have next to no such
%   splits near the root: there the order is the attributes' index order. The search at
%   the bound (where nothing fails: a path can test every attribute) is then a greedy
%   tree on index order, which memorises (remy_tumorigenesis' E2F1_medium: depth 17,
%   11,118 nodes, 67% of held-out values right; its smallest depth is 5) and costs most
%   of the budget; the searches below it run out before the smallest depth. The greedy
%   tree orders by impurity instead and does not backtrack. A cell whose search ends in
%   time is untouched: this is only what a budget that ran out gives.
out_of_budget(Outcome0, P, Outcome) :-
    (   Outcome0 = exhausted(Why)
    ->  (   budget_greedy(P, G)
        ->  Outcome = tree(G, unproven(Why))
        ;   Outcome = Outcome0
        )
    ;   Outcome0 = tree(T, unproven(Why))
    ->  (   budget_greedy(P, G),
            better_fallback(G, T)
        ->  Outcome = tree(G, unproven(Why))
        ;   Outcome = Outcome0
        )
    ;   Outcome = Outcome0
    ).

%   budget_greedy(+P, -Tree) is semidet: the greedy tree of P's cell within a fresh
%   budget of the cell's size; fails if that runs out too
budget_greedy(p(Ix, Ctx, Opts, St), Tree) :-
    ix_count(Ix, Count),
    All is (1 << (Count + 1)) - 2,
    set_budget(St, Opts),
    catch(greedy_tree(All, Ctx, Tree), lead1_budget(_), fail).

%   better_fallback(+G, +T): the greedy tree G is shallower than the unproven tree T
%   (the searched one kept at equal depth)
better_fallback(G, T) :-
    searched_depth(G, DG),
    searched_depth(T, DT),
    DG < DT.

%!  greedy_tree(+S, +Ctx, -Tree) is semidet.
%
%   A consistent tree of the non-leaf subset S without backtracking: each node takes the
%   candidate whose non-leaf children hold the least class impurity (the sum over them
%   of n * H, n the child's instances and H the entropy of their classes; leaves count
%   0), ties by index; leaves, `other` groups and guards as the search makes them
%   (try_candidates/8). Its depth is at most the number of attributes (each path tests
%   an attribute once: one that takes a single value on a subset is no candidate). One
%   node expansion per split, counted against the budget (tick/1). The memo is neither
%   read nor written: these trees are not the search's answers.
greedy_tree(S, Ctx, Tree) :-
    tick(Ctx),
    ctx_node_classes(Ctx, S, SC),
    ctx_nattrs(Ctx, NAttrs),
    scratch_kids(1, NAttrs, S, SC, 0-0, Ctx, _, CL),
    ctx_classes(Ctx, Classes),
    foldl(impurity_candidate(Classes), CL, Keyed, []),
    keysort(Keyed, [_-cand(J, Branches, Other)|_]),
    maplist(greedy_branch(Ctx), Branches, Bs),
    attr_name(J, Ctx, Attr),
    other_tree(Other, J, S, Bs, Ctx, Bs2, OT),
    guard_branches(Bs2, J, S, Ctx, Bs1),
    Tree = split(Attr, Bs1, OT).

impurity_candidate(_, none) --> !.
impurity_candidate(Classes, _-cand(J, Branches, Other)) -->
    { foldl(child_impurity(Classes), Branches, 0.0, I) },
    [I-cand(J, Branches, Other)].

child_impurity(Classes, ch(_, Sv, Leaf, _), I0, I) :-
    (   Leaf == node
    ->  N is popcount(Sv),
        foldl(class_entropy(Sv), Classes, 0.0, E),
        I is I0 + N * log(N) - E
    ;   I = I0
    ).

class_entropy(Sv, _-B, E0, E) :-
    Nk is popcount(Sv /\ B),
    (   Nk =:= 0 -> E = E0 ; E is E0 + Nk * log(Nk) ).

greedy_branch(Ctx, ch(V, Sv, Leaf, _), V-T) :-
    (   Leaf == node -> greedy_tree(Sv, Ctx, T) ; T = leaf(Leaf) ).

%   learn_cell_at(+Ix, +Tag, +Cell, +Opts, +Delta, +St, +Budget, -Outcome): learn_cell/7
%   at Opts.max_depth, an integer; Budget `true` starts the cell's node budget and time
%   limit, `false` goes on with what is left of them (a deeper try of the same cell)
learn_cell_at(Ix, Tag, Cell, Opts, NewBit, St, Budget, Outcome) :-
    cell_search_ctx(Ix, Tag, Cell, Opts, NewBit, St, Ctx),
    search_cell(Ix, Ctx, Opts, St, Budget, Outcome).

%   the context of Cell's search with Opts (its rank, and with own_first the cell's own
%   label first and every child deepened; across depths with exact_depth)
cell_search_ctx(Ix, Tag, Cell, Opts, NewBit, St, Ctx) :-
    leaf_mode(Opts, Mode),
    cell_ctx(Ix, Tag, Cell, NewBit, St, Mode, Opts.max_depth, Ctx0),
    (   get_dict(rank, Opts, Rank)
    ->  set_rank_of_ctx(Rank, Ctx0, Ctx00),
        (   get_dict(own_first, Opts, true)
        ->  set_deepen_of_ctx(true, Ctx00, Ctx1)
        ;   Ctx1 = Ctx00
        )
    ;   Ctx1 = Ctx0
    ),
    (   get_dict(exact_depth, Opts, true) -> set_across_of_ctx(true, Ctx1, Ctx) ; Ctx = Ctx1 ).

%   own_rank(+Ctx, -Own): with option own_first (ctx `deepen`), Own is the searched cell:
%   its own label ranks between the action (rank 0) and the agent's attributes (rank 1)
%   of search relative (tree.pl's near_rank/4), so that of the splits that give a subtree
%   of the least depth the one on the cell itself is tried first; else `none`. PutNear's
%   `drop` at the cell in front: "an empty cell takes what is carried, any other keeps
%   its label" (a split on the cell, then on `carrying` where it is empty) is then the
%   law, where the split on `carrying` first, just as deep, lists for every object
%   carried what its own drops showed (into a wall: "stays") and knows nothing else.
own_rank(Ctx, Own) :-
    (   ctx_deepen(Ctx, true) -> ctx_cell(Ctx, Own) ; Own = none ).

%   search_cell(+Ix, +Ctx, +Opts, +St, +Budget, -Outcome): the search of Ctx's cell at
%   Opts.max_depth (the same as Ctx's)
search_cell(Ix, Ctx, Opts, St, Budget, Outcome) :-
    ix_count(Ix, Count),
    All is (1 << (Count + 1)) - 2,
    (   Count =:= 0
    ->  Outcome = failed
    ;   ctx_node_classes(Ctx, All, SC),
        child_leaf(All, SC, Ctx, Leaf, _),
        (   Leaf \== node
        ->  guarded_leaf(Leaf, All, Ctx, T0),
            Outcome = tree(T0)
        ;   ( Budget == true -> set_budget(St, Opts) ; true ),
            (   get_dict(exact_depth, Opts, true) -> Root = exact ; Root = Opts.search ),
            catch(search_root(Root, All, Opts.max_depth, Ctx, Res),
                  lead1_budget(Why), Res = exhausted(Why)),
            (   Res = tree(T) -> Outcome = tree(T)
            ;   Res == fail -> Outcome = failed
            ;   Outcome = Res
            )
        )
    ).

%   the leaf rules: `paper`, `frame` (the frame rule) or `abstain` (the frame rule, and
%   no prediction without support: other_tree/7, guarded_leaf/4)
leaf_mode(Opts, Mode) :-
    (   Opts.search == shallowest
    ->  ( get_dict(abstain, Opts, false) -> Mode = frame ; Mode = abstain )
    ;   Mode = paper
    ).

set_budget(St, Opts) :-
    B = Opts.node_budget,
    (   B == inf -> Left = inf ; Left = B ),
    nb_set_left_of_st(Left, St),
    TL = Opts.time_limit,
    (   TL == inf -> D = inf ; get_time(Now), D is Now + TL ),
    nb_set_deadline_of_st(D, St).

search_root(paper, S, Max, Ctx, Res) :-
    solve(S, Max, [], Ctx, Res).
search_root(exact, S, Max, Ctx, Res) :-         % one depth (auto_cell/3)
    solve(S, Max, [], Ctx, Res).
search_root(shallowest, S, Max, Ctx, Res) :-
    shallowest(1, Max, S, [], Ctx, Res).
search_root(shallowest_plain, S, Max, Ctx, Res) :-
    shallowest(1, Max, S, [], Ctx, Res).

%   shallowest(+L, +Max, +S, +Path, +Ctx, -Res): the searches of S at depths L..Max, the
%   first tree found (Path: the tests above S, [] at the root; action_fallback/8 searches
%   an action's instances below the root's test on the action)
shallowest(L, Max, S, Path, Ctx, Res) :-
    (   L > Max
    ->  Res = fail
    ;   solve(S, L, Path, Ctx, Res0),
        (   Res0 == fail
        ->  L1 is L + 1,
            shallowest(L1, Max, S, Path, Ctx, Res)
        ;   Res = Res0
        )
    ).

%   solve(+S, +R, +Path, +Ctx, -Res): S a non-leaf subset, R the remaining depth, Path
%   the tests from the root to it (J-V pairs, the last first); Res is tree(T) or fail
solve(S, R, Path, Ctx, Res) :-
    (   R =:= 0
    ->  Res = fail
    ;   known_answer(S, R, Ctx, Res0)
    ->  hit(Ctx), Res = Res0
    ;   below_bound(S, R, Path, Ctx)     % more tests needed than R (max_depth auto)
    ->  Res = fail
    ;   expand(S, R, Path, Ctx, Res, Open),
        (   unused_answer(Path, Res, Ctx)
        ->  true
        ;   remember_answer(S, R, Ctx, Res, Open)
        )
    ).

%   unused_answer(+Path, +Res, +Ctx): the tree found at the root is not memoised. The
%   next rebuild of the cell has an instance more at its root, so no lookup finds the
%   entry (task 10's LEAD1 trial: 12,829 root trees stored, none read again), and the
%   whole tree was the largest clause the memo compiled. With max_depth `auto` (ctx
%   `across`) the searches of one cell at other depths read it (answer_across/3), and
%   a failure answers every superset (inherited_failure/3): both are kept. Leaving an
%   entry out changes no tree, only the work of a search of the same root again.
unused_answer([], tree(_), Ctx) :-
    ctx_across(Ctx, false).

hit(Ctx) :-
    ctx_counter(Ctx, St),
    st_hits(St, H0), H is H0 + 1, nb_set_hits_of_st(H, St).

tick(Ctx) :-
    ctx_counter(Ctx, St),
    st_nodes(St, N0),
    st_left(St, Left),
    st_deadline(St, Deadline),
    N is N0 + 1,
    nb_set_nodes_of_st(N, St),
    (   Left == inf -> true
    ;   Left =< 0 -> throw(lead1_budget(nodes))
    ;   Left1 is Left - 1, nb_set_left_of_st(Left1, St)
    ),
    (   Deadline == inf -> true
    ;   get_time(Now), Now > Deadline -> throw(lead1_budget(time))
    ;   true
    ).

%   expand(+S, +R, +Path, +Ctx, -Res, -Open): one node of the search. At R = 1 every
%   child must be a leaf: only the attributes still open before an update
%   (tree_reuse:open_before/3) or not pruned by a conflicting pair are tried, and those
%   that can still do it are Open, remembered for the next update (`none` at R > 1).
expand(S, R, Path, Ctx, Res, Open) :-
    tick(Ctx),
    ctx_nattrs(Ctx, NAttrs),
    (   R =:= 1                         % the classes' lowest instances only, no SC
    ->  node_reps(S, Ctx, Reps, NClasses),
        (   open_before(S, Ctx, Open0)
        ->  Allowed = Open0
        ;   conflict_pruned(Reps, Ctx, Pruned0),
            highest_pruned(S, Reps, Ctx, Pruned0, Pruned),
            ctx_ones(Ctx, Ones),
            Allowed is (Ones \/ (1 << (4 * NAttrs))) /\ \ Pruned
        ),
        candidates_in(Allowed, S, NClasses, R, Ctx, Cands, 0, Open)
    ;   Open = none,
        ctx_node_classes(Ctx, S, SC),
        (   ctx_rank(Ctx, ranked(_, Groups)), ctx_delta(Ctx, 0)
        ->  Key = none                  % a full build by rank: candidates made lazily
        ;   node_kids(S, SC, Path, R, Ctx, Cands, Key)
        )
    ),
    R1 is R - 1,
    (   var(Cands)
    ->  own_rank(Ctx, Own),
        (   Own == none
        ->  try_groups(Groups, none, S, SC, R1, Path, Ctx, Res)
        ;   Groups = [Action|Rest],             % the action's group, then the cell's
            try_groups([Action, own(Own)|Rest], Own, S, SC, R1, Path, Ctx, Res)
        )
    ;   order_candidates(Cands, Ctx, Ordered),
        try_candidates(Ordered, S, R1, Path, Ctx, Res, 0, Failed),
        (   R > 1, Failed =\= 0, Key \== none
        ->  record_failed(Key, R, S, Failed)
        ;   true
        )
    ).

%   try_groups(+Groups, +Own, +S, +SC, +R1, +Path, +Ctx, -Res): the candidates of one
%   rank group at a time (Groups: the attributes by rank, each group in index order),
%   best utility first within the group: the order order_candidates/3 gives all of them,
%   without making the candidates of the ranks after the one that gives a tree (in a
%   full build, where no split state is kept). Own (own_rank/2) has a group of its own,
%   own(Own), before the attributes', and is left out of the one near_rank/4 put it in
try_groups([], _, _, _, _, _, _, fail).
try_groups([G|Gs], Own, S, SC, R1, Path, Ctx, Res) :-
    ctx_attrs(Ctx, Attrs),
    (   G = own(J) -> Js = [J], Skip = none ; Js = G, Skip = Own ),
    group_candidates(Js, Skip, Attrs, S, SC, Ctx, Cands),
    keysort(Cands, Ordered),
    try_candidates(Ordered, S, R1, Path, Ctx, Res0, 0, _),
    (   Res0 == fail
    ->  try_groups(Gs, Own, S, SC, R1, Path, Ctx, Res)
    ;   Res = Res0
    ).

group_candidates([], _, _, _, _, _, []).
group_candidates([J|Js], Skip, Attrs, S, SC, Ctx, Cands) :-
    (   J == Skip
    ->  Cands = Cands1
    ;   arg(J, Attrs, VB),
        all_children(VB, S, SC, Ctx, L),
        kid_candidate(L, J, SC, Ctx, C),
        (   C == none -> Cands = Cands1 ; Cands = [C|Cands1] )
    ),
    group_candidates(Js, Skip, Attrs, S, SC, Ctx, Cands1).

%   order_candidates(+Cands, +Ctx, -Ordered): best utility first, ties by index (the
%   candidates come in index order; keysort is stable); with a rank (search relative)
%   by rank first: among the splits that give a tree within the depth, the one nearest
%   the agent is found first (tree.pl's near_rank/4)
order_candidates(Cands, Ctx, Ordered) :-
    ctx_rank(Ctx, Rank),
    (   Rank == none
    ->  keysort(Cands, Ordered)
    ;   own_rank(Ctx, Own),
        maplist(rank_key(Rank, Own), Cands, Keyed),
        keysort(Keyed, Sorted),
        pairs_values(Sorted, Ordered)
    ).

rank_key(ranked(Rank, _), Own, C, (K-NU)-C) :-
    C = NU-Cand,
    arg(1, Cand, J),                    % cand(J, ...) or leaves(J, ...)
    (   J == Own -> K = 0.5 ; arg(J, Rank, K) ).

try_candidates([], _, _, _, _, fail, F, F).
try_candidates([_-C0|Cs], S, R1, Path, Ctx, Res, F0, F) :-
    leaves_candidate(C0, cand(J, Branches, Other)),
    (   (   C0 = leaves(_, _)           % R = 1: every branch a leaf, nothing to solve
        ->  maplist(leaf_branch, Branches, Bs)
        ;   solve_branches(Branches, S, R1, [J|Path], Ctx, Bs)
        )
    ->  attr_name(J, Ctx, Attr),
        other_tree(Other, J, S, Bs, Ctx, Bs2, OT),
        guard_branches(Bs2, J, S, Ctx, Bs1),
        Res = tree(split(Attr, Bs1, OT)),
        F = F0
    ;   F1 is F0 \/ (1 << J),
        try_candidates(Cs, S, R1, Path, Ctx, Res, F1, F)
    ).

%   other_tree(+Other, +J, +S, +Bs, +Ctx, -Bs1, -OT): the branches and the `other`
%   subtree of a split on J. In the paper's semantics the `other` group's leaf covers
%   its values and every value S never showed. With the frame rule (search shallowest)
%   the model abstains where its data has no support: the group's values become
%   branches of their own and there is no `other`, so a value no instance of S had is
%   predicted `unknown` (docs/deviations.md). The search (which tree) is the same.
other_tree(none, _, _, Bs, _, Bs, none).
other_tree(ch(_, _, Leaf, _), J, S, Bs, Ctx, Bs1, OT) :-
    (   ctx_mode(Ctx, abstain)
    ->  ctx_attrs(Ctx, Attrs),
        arg(J, Attrs, VB),
        list_to_assoc(Bs, Listed),      % a lookup per value, not a scan of Bs
        findall(V-leaf(Leaf),
                ( member(V-B, VB), S /\ B =\= 0, \+ get_assoc(V, Listed, _) ),
                Group),
        append(Bs, Group, Bs2),
        keysort(Bs2, Bs1),
        OT = none
    ;   Bs1 = Bs, OT = leaf(Leaf)
    ).

%   guard_branches(+Bs, +J, +S, +Ctx, -Bs1): every leaf branch V-leaf(L) of a split
%   on J at S guarded (guarded_leaf/4) on its instances
guard_branches(Bs, J, S, Ctx, Bs1) :-
    (   ctx_mode(Ctx, abstain)
    ->  ctx_attrs(Ctx, Attrs),
        arg(J, Attrs, VB),
        foldl(guard_branch(VB, S, Ctx), Bs, Bs1, VB, _)
    ;   Bs1 = Bs
    ).

%   the branches come in value order, as VB: its pairs are walked once (VB1 what is
%   left after V), or looked up from the start should a value not be found ahead
guard_branch(VB, S, Ctx, V-T0, V-T, VB0, VB1) :-
    (   T0 = leaf(L)
    ->  (   value_bits_from(V, VB0, B, VB1)
        ->  true
        ;   memberchk(V-B, VB), VB1 = VB0
        ),
        Sv is S /\ B,
        guarded_leaf(L, Sv, Ctx, T)
    ;   T = T0, VB1 = VB0
    ).

%!  guarded_leaf(+Leaf, +S, +Ctx, -Tree) is det.
%
%   With the frame rule (search shallowest), a leaf predicts only where every reading
%   its instances S support agrees: the cell's own label (if S keeps it), the class (if
%   S is pure) and the lowest predictive cell. Leaf is the one the leaf rules chose; the
%   others become tests on the percept, a value with no branch predicting `unknown`:
%   class(K) against copy(J) is "cell J is K", copy(J1) against copy(J2) is "cells J1
%   and J2 hold the same value, one S showed there". Where the readings agree nothing changes; where they
%   differ the data cannot tell which is the law, and the model says so. Tree is
%   guard(Leaf, Tests) (tree_alike reads the guard as the leaf it stands for, then
%   replaces it by Tests), or leaf(Leaf) where there is nothing to guard and outside the
%   frame mode.
guarded_leaf(Leaf, S, Ctx, Tree) :-
    (   ctx_mode(Ctx, abstain), \+ ctx_cell(Ctx, Leaf, copy)
    ->  leaf_readings(S, Ctx, Rs0),
        sort([Leaf|Rs0], Rs1),
        selectchk(Leaf, Rs1, Others),
        length(Others, NOthers),
        (   ( NOthers =:= 0 ; NOthers > 2 )
        ->  Tree = leaf(Leaf)
        ;   guard(Others, S, Leaf, Ctx, G),
            Tree = guard(Leaf, G)
        )
    ;   Tree = leaf(Leaf)
    ).

leaf_readings(S, Ctx, Rs) :-
    ctx_class_of(Ctx, CL),
    I0 is lsb(S),
    arg(I0, CL, K0),
    ctx_class_pos(Ctx, CP),             % the complement of K0's instances: no lookup
    ctx_class_nbits(Ctx, CNB),
    arg(I0, CP, P0), arg(P0, CNB, NB0),
    (   S /\ NB0 =:= 0 -> Rs0 = [class(K0)] ; Rs0 = [] ),
    (   own_predictive(S, Ctx, Cell) -> Rs1 = [copy(Cell)|Rs0] ; Rs1 = Rs0 ),
    common_cells(S, Ctx, M),
    mask_copies(M, Rs1, Rs).

%   common_cells(+S, +Ctx, -M): bit J of M for every cell J that equals the class on
%   every instance of S: the AND of the instances' predictive masks for a few
%   instances, else a test of S against every cell's not_equal set (an instance at a
%   time, each step an operation on S, made a root leaf of 80,000 instances quadratic:
%   a third of klamt_tcr's learn)
common_cells(S, Ctx, M) :-
    ctx_ncells(Ctx, NCells),
    (   popcount(S) =< NCells
    ->  ctx_pred_masks(Ctx, PM),
        and_masks(S, PM, -1, M)
    ;   ctx_not_equal(Ctx, NotE),
        common_cells(1, NCells, S, NotE, 0, M)
    ).

common_cells(J, NCells, S, NotE, M0, M) :-
    (   J > NCells
    ->  M = M0
    ;   arg(J, NotE, NE),
        (   S /\ NE =:= 0 -> M1 is M0 \/ (1 << J) ; M1 = M0 ),
        J1 is J + 1,
        common_cells(J1, NCells, S, NotE, M1, M)
    ).

mask_copies(M, Rs0, Rs) :-
    (   M =< 0
    ->  Rs = Rs0
    ;   J is lsb(M),
        M1 is M xor (1 << J),
        mask_copies(M1, [copy(J)|Rs0], Rs)
    ).

and_masks(S, PM, M0, M) :-
    (   S =:= 0 ; M0 =:= 0 )
    ->  M = M0
    ;   I is lsb(S),
        arg(I, PM, MI),
        M1 is M0 /\ MI,
        S1 is S xor (1 << I),
        and_masks(S1, PM, M1, M).

ctx_cell(Ctx, copy(J), copy) :- ctx_cell(Ctx, J).

guard([], _, Leaf, _, leaf(Leaf)).
guard([R|Rs], S, Leaf, Ctx, Tree) :-
    (   memberchk(class(K), [Leaf, R|Rs])
    ->  exclude(==(class(K)), [Leaf, R|Rs], Copies),
        class_guard(Copies, K, leaf(Leaf), Tree)
    ;   Leaf = copy(J1),
        ctx_attrs(Ctx, Attrs),
        arg(J1, Attrs, VB1),
        findall(V-T,
                ( member(V-B, VB1), S /\ B =\= 0,
                  class_guard([R|Rs], V, leaf(Leaf), T) ),
                Bs),
        Tree = split(cell(J1), Bs, none)
    ).

class_guard([], _, Sub, Sub).
class_guard([copy(J)|Cs], K, Sub, split(cell(J), [K-T], none)) :-
    class_guard(Cs, K, Sub, T).

%   every non-leaf child solved one level deeper, the largest first (the likeliest to
%   fail: the order changes nothing but the work), then the branches in value order.
%   A non-leaf child's instances are found again where the candidate does not hold
%   them (one kept in a split state, 0 there).
solve_branches(Branches, S, R1, JPath, Ctx, Bs) :-
    JPath = [J|_],
    ctx_attrs(Ctx, Attrs),
    arg(J, Attrs, VB),
    node_children(Branches, S, VB, Keyed),
    (   Keyed = [_, _|_]
    ->  keysort(Keyed, Sorted)
    ;   Sorted = Keyed
    ),
    solve_nodes(Sorted, R1, JPath, Ctx, Solved),
    maplist(branch_tree(Solved), Branches, Bs).

node_children([], _, _, []).
node_children([ch(V, Sv0, Leaf, _)|T], S, VB, L) :-
    (   Leaf == node
    ->  (   Sv0 =\= 0
        ->  Sv = Sv0
        ;   memberchk(V-B, VB),
            Sv is S /\ B
        ),
        K is -popcount(Sv), L = [K-(V-Sv)|L1]
    ;   L = L1
    ),
    node_children(T, S, VB, L1).

solve_nodes([], _, _, _, []).
solve_nodes([_-(V-Sv)|T], R1, JPath, Ctx, [V-Tree|Ts]) :-
    JPath = [J|Path],
    (   ctx_deepen(Ctx, true)               % own_first: the child's shallowest tree
    ->  shallowest(1, R1, Sv, [J-V|Path], Ctx, Res)
    ;   solve(Sv, R1, [J-V|Path], Ctx, Res)
    ),
    Res = tree(Tree),
    solve_nodes(T, R1, JPath, Ctx, Ts).

leaf_branch(ch(V, _, Leaf, _), V-leaf(Leaf)).

branch_tree(Solved, ch(V, _, Leaf, _), V-Tree) :-
    (   Leaf == node -> memberchk(V-Tree, Solved) ; Tree = leaf(Leaf) ).

                 /*******************************
                 *     PLAIN SAMPLE SETS        *
                 *******************************/

%!  rows_tree(+Rows:list, +Options:list, -Tree) is det.
%
%   BuildTree on a plain sample set, as in the paper's Fig. 6: Rows is a list of
%   `Values-Class`, Values a list (attribute J is cell(J); there is no action). Options
%   max_depth(D) (default 3) and search(paper|shallowest) (default paper). Tree is the
%   tree, or the atom `none` if there is none within the depth. A sample set has no
%   cell of its own, so `shallowest` is `shallowest_plain` here (no frame rule).
rows_tree(Rows, Options, Tree) :-
    option(max_depth(Max), Options, 3),
    option(search(Search0), Options, paper),
    check_search_order(Search0),
    (   Search0 == shallowest -> Search = shallowest_plain ; Search = Search0 ),
    rows_index(Rows, Ix),
    gensym(lead1_rows_, Tag),
    new_counter(St),
    Opts = _{search:Search, max_depth:Max, node_budget:inf, time_limit:inf},
    setup_call_cleanup(
        true,
        learn_cell(Ix, Tag, 1, Opts, 0, St, Out),
        forget_memo(Tag)),
    (   ( Out = tree(T) ; Out = tree(T, _) ) -> Tree = T ; Tree = none ).

%!  rows_utilities(+Rows:list, -Ranking:list) is det.
%
%   The utility U (formula 2) of splitting the whole sample set Rows (as rows_tree/3)
%   on every attribute taking two or more values, as `J-U` pairs best first (ties by
%   index); U is exact (an integer or a rational such as 3r2).
rows_utilities(Rows, Ranking) :-
    rows_index(Rows, Ix),
    new_counter(St),
    cell_ctx(Ix, none, 1, 0, St, paper, 2, Ctx),
    ix_count(Ix, Count),
    ctx_nattrs(Ctx, NAttrs),
    ctx_classes(Ctx, Classes),
    All is (1 << (Count + 1)) - 2,
    node_classes(Classes, All, 1, SC),
    scratch_kids(1, NAttrs, All, SC, 0-0, Ctx, _, CL),
    exclude(==(none), CL, Cands),
    keysort(Cands, Sorted),
    maplist([NU-cand(J, _, _), J-U]>>(U is -NU), Sorted, Ranking).
