/*  LEAD1 world-model learner: the paper's decision trees (SPEC section 4).
*/
:- module(tree,
          [ learn_model/2,              % +Model, +Options
            update_model/5,             % +Model, +Percept, +Action, +Next, -Rebuilt
            predict_percept/4,          % +Model, +Percept, +Action, -Next
            predict_cell/5,             % +Model, +Cell, +Percept, +Action, -Label
            predict_percepts/3,         % +Model, +Queries, -Nexts
            model_tree/3,               % ?Model, ?Cell, ?Tree
            model_option/3,             % ?Model, ?Key, ?Value
            model_stats/2,              % +Model, -Dict
            model_consistent/2,         % +Model, -Violations
            clear_model/1,              % +Model
            set_model_trees/2,          % +Model, +CellTreePairs
            clear_memo/1,               % +Model
            tree_prediction/4,          % +Tree, +Percept:compound, +Action, -Label
            tree_depth/2,               % +Tree, -Depth
            tree_leaves/2,              % +Tree, -Count
            rows_tree/3,                % +Rows, +Options, -Tree
            rows_utilities/2            % +Rows, -Ranking
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(option)).
:- use_module(library(error)).
:- use_module(library(yall)).
:- use_module(library(aggregate)).
:- use_module(experience).

/** <module> BuildTree: the world model's decision trees

One decision tree per percept cell J predicts that cell's next label from the percept and
the action, o^J_{t+1} = f_J(o_t, a_t) (paper section 3.1, SPEC section 4). A tree is

    leaf(class(Label))                 predict Label
    leaf(copy(J))                      predict the label of percept cell J (1-based)
    split(Attr, Branches, Other)       Attr is action or cell(J); Branches a list of
                                       Value-Subtree pairs sorted by Value (standard
                                       order); Other is none or the Subtree for every
                                       value not listed (the paper's "other" branch)

and the trees of a model are the facts model_tree(Model, Cell, Tree). A cell whose search
failed (no consistent tree within MaxDepth) or ran out of budget has no fact; its
prediction is the atom `unknown`, as is that of an unseen value with no `other` branch.

BuildTree, exactly as SPEC section 4 fixes it: (1) one class -> class leaf; (2) else the
lowest-index cell whose value equals the class on every instance -> copy leaf (the action
is never predictive); (3) else at MaxDepth -> failure; (4) else, for every attribute taking
two or more values, split, aggregate into `other` the largest group (then: most instances,
then smallest first value) of two or more values whose children would be identical
leaves, rank by utility U (formula 2) on the aggregated children, best first, ties by
index (cells 1..n, then the action), and try each in turn: every non-leaf child is built
one level deeper, a failing child moves on to the next attribute.

Search orders (option search/1): `paper` returns the first consistent tree of depth <=
MaxDepth in that order. `shallowest_plain` runs the same search with depth limits
1..MaxDepth and returns the first tree found at the smallest limit. `shallowest` (the
default extension, ours) is `shallowest_plain` with one change in how leaves are
labelled, the frame rule: a node whose instances all keep the cell's own label is the
leaf copy(Cell) ("nothing changes here"), before the class and lowest-index rules.
Which nodes are leaves is unchanged, so the depth found is the same and the tree is still
a shallowest consistent one; only the labels (and hence the `other` groups and U) differ.
It fixes what made plain shallowest trees transfer imperfectly: a small branch such as
"the move is blocked by water" whose few instances happen to show one label became a
class leaf ("sand") or a coincidental copy of a lower cell, where the law is "the cell
keeps its label". Measured (benchmarks/bench_learner.py, 4 random 5x5 training layouts,
5 unseen test layouts): at 600 transitions plain 97.3-99.5% of next cells over five data
seeds, frame 100% (every percept exact).

Implementation. Instance subsets are bitsets (unbounded integers, bit I = instance I);
for every attribute and value the set of instances taking it, and for every cell and
class the set of instances in that class, are kept in a per-model index (a global
variable, extended in place as instances arrive and rebuilt from the experience store
when missing). Predictive attributes are found through per-instance masks (the cells
holding a given label). The result of solving a subset at a remaining depth, for a cell,
is memoised (the DL8.5 / MurTree idea) in memo/5 facts that live as long as the
experience does: instances never change, so a subset that does not contain a new
instance keeps its answer across rebuilds, and a subset that had no tree within a depth
still has none when an instance is added (trees restrict), so the failure of S \ {new}
answers S, where \ {new} is every instance added since the cell was last built
(cell_built/3). Rebuilds after an update reuse more than answers (node_kids/7): the
ranking of a node at depth R >= 2 is kept per path of tests from the root, and the next
rebuild's node at that path (the same tests on more instances) recomputes only the
children the added instances reach, and the utility only of the attributes whose
changed children changed their leaf or classes; attributes that failed there are left
out (they fail on every superset). Nodes expanded and cache hits are counted per tree
(these counts, not the trees, depend on what was reused).
*/

:- dynamic
    model_tree/3,                       % Model, Cell, Tree
    model_option/3,                     % Model, Key, Value
    cell_status/3,                      % Model, Cell, failed(MaxDepth) | exhausted(Why)
    model_stat/2,                       % Model, Dict of the last learn/update
    model_total/3,                      % Model, Key, Count (cumulative)
    memo/5,                             % Tag, Cell, R, Subset, Result
    memo_open/4,                        % Tag, Cell, Subset, Attrs (see expand/4)
    cell_built/3,                       % Tag, Cell, Count of instances at its last build
    state_key/2,                        % Tag, Key of a split state (see node_kids/7)
    path_failed/4,                      % Key, R, Subset, Attrs (see record_failed/4)
    memo_gen/3.                         % Model, Tag, Generation

%!  model_tree(?Model, ?Cell, ?Tree) is nondet.
%
%   The learned tree of Cell (1-based) of Model; no fact for a cell without a tree.

%!  model_option(?Model, ?Key, ?Value) is nondet.
%
%   The options Model was last learned with (max_depth, search, node_budget, time_limit,
%   shape), reused by update_model/5.

:- det(learn_model/2).
:- det(update_model/5).
:- det(predict_percept/4).
:- det(model_stats/2).
:- det(set_model_trees/2).

defaults([max_depth(3), search(paper), node_budget(inf), time_limit(inf),
          memo_limit(400000)]).

                 /*******************************
                 *          LEARNING            *
                 *******************************/

%!  learn_model(+Model:atom, +Options:list) is det.
%
%   (Re)build the tree of every cell of Model from all its stored instances. Options:
%
%     - max_depth(D): at most D tests on a path (default 3, the paper's MaxDepth)
%     - search(S): `paper` (default), `shallowest` or `shallowest_plain` (see the module
%       header: `shallowest` adds the frame rule for leaves to `shallowest_plain`)
%     - node_budget(N): most nodes a single tree's search may expand (default inf)
%     - time_limit(Sec): most seconds a single tree's search may take (default inf);
%       checked at every node expansion, so a search stops within one node's work of
%       its limit
%     - shape(H, W): the percept's shape (recorded only)
%     - memo_limit(N): forget the memo once it holds more than N entries (default 400000)
%
%   A cell with no consistent tree within MaxDepth, or whose search ran out of budget,
%   keeps no tree; model_stats/2 lists both kinds.
learn_model(Model, Options) :-
    must_be(atom, Model),
    must_be(list, Options),
    get_time(T0),
    store_options(Model, Options),
    model_opts(Model, Opts),
    prepare(Model, Opts, Ix, Tag),
    retractall(model_tree(Model, _, _)),
    retractall(cell_status(Model, _, _)),
    arg(3, Ix, NCells),
    new_counter(St),
    forall(between(1, NCells, Cell),
           learn_cell_store(Model, Ix, Tag, Cell, Opts, 0, St)),
    get_time(T1),
    numlist_or_empty(NCells, Cells),
    record_stats(Model, learn, Cells, St, T1-T0).

numlist_or_empty(N, L) :-
    (   N >= 1 -> numlist(1, N, L) ; L = [] ).

learn_cell_store(Model, Ix, Tag, Cell, Opts, NewBit, St) :-
    learn_cell(Ix, Tag, Cell, Opts, NewBit, St, Outcome),
    arg(2, Ix, Count),
    set_cell_built(Tag, Cell, Count),
    store_outcome(Outcome, Model, Cell, Opts).

store_outcome(tree(T), Model, Cell, _) :-
    retractall(cell_status(Model, Cell, _)),
    assertz(model_tree(Model, Cell, T)).
store_outcome(failed, Model, Cell, Opts) :-
    retractall(cell_status(Model, Cell, _)),
    assertz(cell_status(Model, Cell, failed(Opts.max_depth))).
store_outcome(exhausted(Why), Model, Cell, _) :-
    retractall(cell_status(Model, Cell, _)),
    assertz(cell_status(Model, Cell, exhausted(Why))).

%!  update_model(+Model:atom, +Percept:list, +Action:atom, +Next:list,
%!               -Rebuilt:list(integer)) is det.
%
%   Add the triple to Model's experience and rebuild only the trees that mispredict it
%   or give no prediction for it, with the options Model was learned with. Rebuilt is
%   the list of cells rebuilt. An identical triple already stored changes nothing
%   (Rebuilt = []). Cells proved to have no tree within MaxDepth are not retried (more
%   instances cannot make one exist); cells that ran out of budget are.
update_model(Model, Percept, Action, Next, Rebuilt) :-
    must_be(atom, Model),
    get_time(T0),
    add_transition(Model, Percept, Action, Next, New),
    new_counter(St),
    (   New == false
    ->  Rebuilt = []
    ;   model_opts(Model, Opts),
        prepare(Model, Opts, Ix, Tag),
        arg(2, Ix, Id),
        NewBit is 1 << Id,
        PT =.. [p|Percept],
        NT =.. [p|Next],
        arg(3, Ix, NCells),
        findall(Cell,
                ( between(1, NCells, Cell),
                  \+ cell_status(Model, Cell, failed(_)),
                  \+ ( model_tree(Model, Cell, T),
                       tree_prediction(T, PT, Action, V),
                       arg(Cell, NT, V) ) ),
                Rebuilt),
        forall(member(Cell, Rebuilt),
               ( retractall(model_tree(Model, Cell, _)),
                 new_since_built(Tag, Cell, Id, NewBit, Delta),
                 learn_cell(Ix, Tag, Cell, Opts, Delta, St, Out),
                 set_cell_built(Tag, Cell, Id),
                 store_outcome(Out, Model, Cell, Opts) ))
    ),
    get_time(T1),
    record_stats(Model, update, Rebuilt, St, T1-T0).

%   the instances added since Cell was last built (at least the new one, Id): the memo
%   holds the answers for the subsets without them (see solve/4)
new_since_built(Tag, Cell, Id, NewBit, Delta) :-
    (   cell_built(Tag, Cell, C0), C0 < Id
    ->  Delta is ((1 << (Id + 1)) - 1) xor ((1 << (C0 + 1)) - 1)
    ;   Delta = NewBit
    ).

set_cell_built(Tag, Cell, Count) :-
    retractall(cell_built(Tag, Cell, _)),
    assertz(cell_built(Tag, Cell, Count)).

store_options(Model, Options) :-
    defaults(Defs),
    findall(K-V,
            ( member(D, Defs),
              functor(D, K, 1), arg(1, D, Def),
              Q =.. [K, V],
              option(Q, Options, Def) ),
            KVs0),
    (   option(shape(H, W), Options)
    ->  must_be(positive_integer, H), must_be(positive_integer, W),
        append(KVs0, [shape-[H, W]], KVs)
    ;   KVs = KVs0
    ),
    forall(member(K-V, KVs), check_option(K, V)),
    retractall(model_option(Model, _, _)),
    forall(member(K-V, KVs), assertz(model_option(Model, K, V))).

check_option(max_depth, V) :- !, must_be(nonneg, V).
check_option(search, V) :- !,
    (   memberchk(V, [paper, shallowest, shallowest_plain])
    ->  true
    ;   domain_error(search_order, V)
    ).
check_option(node_budget, V) :- !, ( V == inf -> true ; must_be(positive_integer, V) ).
check_option(time_limit, V) :- !,
    (   V == inf -> true ; must_be(number, V), ( V > 0 -> true ; domain_error(positive, V) ) ).
check_option(memo_limit, V) :- !, must_be(nonneg, V).
check_option(_, _).

model_opts(Model, Opts) :-
    defaults(Defs),
    foldl(model_opt(Model), Defs, _{}, Opts).

model_opt(Model, D, O0, O) :-
    functor(D, K, 1),
    arg(1, D, Def),
    (   model_option(Model, K, V) -> true ; V = Def ),
    put_dict(K, O0, V, O).

%   the index (extended to the whole store), the memo tag, and memo housekeeping
prepare(Model, Opts, Ix, Tag) :-
    model_index(Model, Ix),
    atomic_list_concat([Model, '/', Opts.search], Tag),
    ensure_memo_tag(Model, Tag),
    memo_housekeeping(Model, Opts.memo_limit).

ensure_memo_tag(Model, Tag) :-
    experience_state(Model, Gen, _),
    (   memo_gen(Model, Tag, Gen)
    ->  true
    ;   forget_memo(Tag),
        retractall(memo_gen(Model, Tag, _)),
        assertz(memo_gen(Model, Tag, Gen))
    ).

memo_housekeeping(Model, Limit) :-
    (   model_total(Model, memo_entries, N), N > Limit
    ->  clear_memo(Model)
    ;   true
    ).

%!  clear_memo(+Model:atom) is det.
%
%   Forget every memoised subproblem of Model (the next build starts cold).
clear_memo(Model) :-
    forall(retract(memo_gen(Model, Tag, _)),
           forget_memo(Tag)),
    retractall(model_total(Model, memo_entries, _)).

forget_memo(Tag) :-
    retractall(memo(Tag, _, _, _, _)),
    retractall(cell_built(Tag, _, _)),
    forall(retract(state_key(Tag, Key)),
           ( forall(recorded(Key, _, Ref), erase(Ref)),
             retractall(path_failed(Key, _, _, _)) )),
    retractall(memo_open(Tag, _, _, _)).

%!  clear_model(+Model:atom) is det.
%
%   Forget Model's trees, options, statistics and memo (not its experience).
clear_model(Model) :-
    clear_memo(Model),
    retractall(model_tree(Model, _, _)),
    retractall(model_option(Model, _, _)),
    retractall(cell_status(Model, _, _)),
    retractall(model_stat(Model, _)),
    retractall(model_total(Model, _, _)).

%!  set_model_trees(+Model:atom, +Pairs:list) is det.
%
%   Make the Cell-Tree pairs in Pairs Model's trees, forgetting its old trees, options,
%   statistics and memo (as clear_model/1). The one way other modules (model files,
%   hand-built trees) give a model its trees: model_tree/3 is owned here.
set_model_trees(Model, Pairs) :-
    must_be(list, Pairs),
    clear_model(Model),
    forall(member(Cell-Tree, Pairs), assertz(model_tree(Model, Cell, Tree))).

                 /*******************************
                 *          STATISTICS          *
                 *******************************/

new_counter(st(0, 0, 0, inf)).          % nodes, cache hits, budget left, deadline

record_stats(Model, Op, Cells, st(Nodes, Hits, _, _), Secs0) :-
    Secs is Secs0,
    findall(C, cell_status(Model, C, failed(_)), Failed),
    findall(C-W, cell_status(Model, C, exhausted(W)), Exh),
    aggregate_all(count, model_tree(Model, _, _), Trees),
    experience_width(Model, NCells),
    transition_count(Model, Count),
    add_total(Model, nodes, Nodes, TN),
    add_total(Model, cache_hits, Hits, TH),
    add_total(Model, memo_entries, Nodes, ME),
    pairs_keys(Exh, ExhCells),
    Dict = _{op:Op, cells:NCells, instances:Count, trees:Trees, nodes:Nodes,
             cache_hits:Hits, failed:Failed, exhausted:ExhCells, rebuilt:Cells,
             seconds:Secs, total_nodes:TN, total_cache_hits:TH, memo_entries:ME},
    retractall(model_stat(Model, _)),
    assertz(model_stat(Model, Dict)).

add_total(Model, Key, N, Total) :-
    (   retract(model_total(Model, Key, T0)) -> true ; T0 = 0 ),
    Total is T0 + N,
    assertz(model_total(Model, Key, Total)).

%!  model_stats(+Model:atom, -Stats:dict) is det.
%
%   What the last learn_model/2 or update_model/5 did: `op` (learn or update), `cells`,
%   `instances`, `trees` (cells with a tree), `nodes` (nodes expanded), `cache_hits`,
%   `failed` (cells with no consistent tree within MaxDepth), `exhausted` (cells whose
%   search ran out of node or time budget), `rebuilt` (cells (re)built), `seconds`, and
%   the cumulative `total_nodes`, `total_cache_hits`, `memo_entries`.
model_stats(Model, Stats) :-
    (   model_stat(Model, S0)
    ->  Stats = S0
    ;   experience_width(Model, NCells),
        transition_count(Model, Count),
        Stats = _{op:none, cells:NCells, instances:Count, trees:0, nodes:0,
                  cache_hits:0, failed:[], exhausted:[], rebuilt:[], seconds:0,
                  total_nodes:0, total_cache_hits:0, memo_entries:0}
    ).

                 /*******************************
                 *           THE INDEX          *
                 *******************************/

%   ix(Gen, Count, NCells, NAttrs, Attrs, Nexts, Cls, PMs, IMs, Codes, Ones, NEs)
%     Attrs  a(VB1, ..., VBm): VBj the sorted list of Value-Bits of attribute j
%            (cells 1..n, the action n+1)
%     Nexts  a(NB1, ..., NBt): NBc the sorted list of Class-Bits of target cell c
%     Cls    a(CL1, ..., CLt): CLc = i(K1, ..., KCap), Ki the class of instance i at c
%     PMs    a(PM1, ..., PMt): PMc = i(M1, ..., MCap), Mi the bitmask of the cells j
%            whose value in instance i equals its class at c (the candidates for a
%            predictive attribute); unused slots hold 0
%     IMs    i(IM1, ..., IMCap): IMi = im(Action, Packed, Percept), Packed the percept
%            as one integer, 4 bits a cell (cell j at bits 4j..4j+3) holding its
%            label's code, or `none` once a model has more than 15 labels
%     Codes  codes(Label-Code pairs), codes 1, 2, ... in order of appearance
%     Ones   the integer with bit 4j set for every cell j (the "nibble" positions)
%     NEs    a(X1, ..., Xt): Xc = 0 or ne(Count, NotE), the NotE of target cell c (see
%            cell_ctx/7) for instances 1..Count, brought up to date when used

model_index(Model, Ix) :-
    experience_state(Model, Gen, Count),
    atom_concat(lead1_tree_ix_, Model, Key),
    (   nb_current(Key, Ix0),
        Ix0 = ix(Gen, C0, NC0, _, _, _, _, _, _, _, _, _),
        C0 =< Count,
        experience_width(Model, NC0)
    ->  (   C0 < Count
        ->  C1 is C0 + 1,
            forall(between(C1, Count, Id),
                   ( experience_instance(Model, Id, P, A, N),
                     nb_getval(Key, IxG),
                     index_add(IxG, Id, P, A, N) ))
        ;   true
        ),
        nb_getval(Key, Ix)
    ;   findall(Id-t(P, A, N), experience_instance(Model, Id, P, A, N), Insts),
        experience_width(Model, NCells),
        NAttrs is NCells + 1,
        build_index(Insts, Gen, Count, NCells, NAttrs, NCells, Ix0),
        nb_setval(Key, Ix0),
        nb_getval(Key, Ix)
    ).

build_index(Insts, Gen, Count, NCells, NAttrs, NTargets, Ix) :-
    numlist_or_empty(NAttrs, Js),
    maplist(attr_bits(Insts, NCells), Js, VBs),
    Attrs =.. [a|VBs],
    numlist_or_empty(NTargets, Cs),
    maplist(next_bits(Insts), Cs, NBs),
    Nexts =.. [a|NBs],
    Cap is max(64, 2*Count),
    findall(x(N, Masks), ( member(_-t(P, _, N), Insts), percept_masks(P, NCells, Masks) ),
            Xs),
    maplist(class_array(Xs, Cap), Cs, CLs),
    Cls =.. [a|CLs],
    maplist(pm_array(Xs, Cap), Cs, PMl),
    PMs =.. [a|PMl],
    findall(L, ( between(1, NCells, J), arg(J, Attrs, VB), member(L-_, VB) ), Ls0),
    sort(Ls0, Ls),
    foldl([L, C0-[L-C0|T], C1-T]>>(C1 is C0 + 1), Ls, 1-Codes0, _-[]),
    Codes = codes(Codes0),
    maplist(instance_im(Codes, NCells), Insts, IMl),
    padded_array(IMl, Cap, IMs),
    nibble_ones(NCells, Ones),
    length(NEl, NTargets), maplist(=(0), NEl),
    NEs =.. [a|NEl],
    Ix = ix(Gen, Count, NCells, NAttrs, Attrs, Nexts, Cls, PMs, IMs, Codes, Ones, NEs).

instance_im(codes(Codes), NCells, _-t(P, A, _), im(A, Packed, P)) :-
    packed(Codes, NCells, P, Packed).

packed(Codes, NCells, P, Packed) :-
    (   last(Codes, _-Max), Max > 15
    ->  Packed = none
    ;   numlist_or_empty(NCells, Js),
        foldl(pack_cell(Codes, P), Js, 0, Packed)
    ).

pack_cell(Codes, P, J, X0, X) :-
    arg(J, P, L),
    memberchk(L-C, Codes),
    X is X0 \/ (C << (4 * J)).

nibble_ones(NCells, Ones) :-
    numlist_or_empty(NCells, Js),
    foldl([J, O0, O]>>(O is O0 \/ (1 << (4 * J))), Js, 0, Ones).

class_array(Xs, Cap, C, Arr) :-
    findall(K, ( member(x(N, _), Xs), arg(C, N, K) ), Ks),
    padded_array(Ks, Cap, Arr).

pm_array(Xs, Cap, C, Arr) :-
    findall(M, ( member(x(N, Masks), Xs), arg(C, N, K), mask_of(K, Masks, M) ), Ms),
    padded_array(Ms, Cap, Arr).

mask_of(K, Masks, M) :-
    (   memberchk(K-M0, Masks) -> M = M0 ; M = 0 ).

%   i(E1, ..., En, 0, ...): slot I is instance I (bit I; bit 0 is never used)
padded_array(Es, Cap, Arr) :-
    length(Es, Len),
    Pad is Cap - Len,
    length(Zs, Pad), maplist(=(0), Zs),
    append(Es, Zs, Slots),
    Arr =.. [i|Slots].

attr_bits(Insts, NCells, J, VB) :-
    (   J =< NCells
    ->  findall(V-Id, ( member(Id-t(P, _, _), Insts), arg(J, P, V) ), Pairs)
    ;   findall(V-Id, member(Id-t(_, V, _), Insts), Pairs)
    ),
    pairs_bits(Pairs, VB).

next_bits(Insts, C, NB) :-
    findall(V-Id, ( member(Id-t(_, _, N), Insts), arg(C, N, V) ), Pairs),
    pairs_bits(Pairs, NB).

pairs_bits(Pairs, VB) :-
    keysort(Pairs, Sorted),
    group_pairs_by_key(Sorted, Groups),
    maplist([V-Ids, V-Bits]>>ids_bits(Ids, Bits), Groups, VB).

%   OR of 1<<I for I in Ids, in a balanced reduction (no quadratic bigint copying)
ids_bits(Ids, Bits) :-
    maplist([I, B]>>(B is 1 << I), Ids, Bs),
    or_reduce(Bs, Bits).

or_reduce([], 0).
or_reduce([B], B) :- !.
or_reduce(Bs, Bits) :-
    or_pairs(Bs, Bs1),
    or_reduce(Bs1, Bits).

or_pairs([], []).
or_pairs([B], [B]) :- !.
or_pairs([A, B|T], [C|R]) :- C is A \/ B, or_pairs(T, R).

percept_masks(P, NCells, Masks) :-
    findall(V-J, ( between(1, NCells, J), arg(J, P, V) ), Pairs),
    pairs_bits(Pairs, Masks).

index_add(Ix, Id, P, A, N) :-
    Ix = ix(_, _, NCells, NAttrs, Attrs, Nexts, Cls0, _, _, Codes0, _, _),
    add_codes(P, NCells, Codes0, Codes),
    (   Codes == Codes0 -> true ; nb_setarg(10, Ix, Codes) ),
    Bit is 1 << Id,
    forall(between(1, NCells, J),
           ( arg(J, P, V), arg(J, Attrs, VB0), vb_add(VB0, V, Bit, VB),
             nb_setarg(J, Attrs, VB) )),
    arg(NAttrs, Attrs, AB0), vb_add(AB0, A, Bit, AB), nb_setarg(NAttrs, Attrs, AB),
    functor(Nexts, _, NT),
    forall(between(1, NT, C),
           ( arg(C, N, K), arg(C, Nexts, NB0), vb_add(NB0, K, Bit, NB),
             nb_setarg(C, Nexts, NB) )),
    arg(1, Cls0, CL0),
    functor(CL0, _, Cap),
    (   Id > Cap
    ->  Cap2 is 2 * Cap,
        grow_arrays(Ix, 7, NT, Cap2),
        grow_arrays(Ix, 8, NT, Cap2),
        arg(9, Ix, IMs0),
        IMs0 =.. [i|OldIMs],
        padded_array(OldIMs, Cap2, IMs1),
        nb_setarg(9, Ix, IMs1)
    ;   true
    ),
    arg(7, Ix, Cls),
    arg(8, Ix, PMs),
    percept_masks(P, NCells, Masks),
    arg(9, Ix, IMs),
    arg(10, Ix, codes(CodeList)),
    packed(CodeList, NCells, P, Packed),
    nb_setarg(Id, IMs, im(A, Packed, P)),
    forall(between(1, NT, C),
           ( arg(C, N, K), mask_of(K, Masks, M),
             arg(C, Cls, CL), nb_setarg(Id, CL, K),
             arg(C, PMs, PM), nb_setarg(Id, PM, M) )),
    nb_setarg(2, Ix, Id).

add_codes(P, NCells, codes(C0), Codes) :-
    numlist_or_empty(NCells, Js),
    foldl(add_code(P), Js, C0, C1),
    Codes = codes(C1).

add_code(P, J, C0, C) :-
    arg(J, P, L),
    (   memberchk(L-_, C0)
    ->  C = C0
    ;   length(C0, N), N1 is N + 1,
        append(C0, [L-N1], C)
    ).

grow_arrays(Ix, Field, NT, Cap) :-
    arg(Field, Ix, Arrs),
    forall(between(1, NT, C),
           ( arg(C, Arrs, Arr0),
             Arr0 =.. [i|Old],
             padded_array(Old, Cap, Arr),
             nb_setarg(C, Arrs, Arr) )).

vb_add([], V, Bit, [V-Bit]).
vb_add([W-B|T], V, Bit, L) :-
    compare(O, V, W),
    (   O == (=) -> B1 is B \/ Bit, L = [W-B1|T]
    ;   O == (<) -> L = [V-Bit, W-B|T]
    ;   L = [W-B|L1], vb_add(T, V, Bit, L1)
    ).

                 /*******************************
                 *          THE SEARCH          *
                 *******************************/

%   ctx(Cell, NAttrs, NCells, Attrs, Classes, NotE, CL, Tag, St, Delta, Mode, PM, IMs,
%       Ones, MaxDepth)
%     Classes  the cell's Class-Bits list; NotE e(NE1, ..., NEn), NEj the complement of
%     the instances whose cell j equals their class; CL and PM the cell's class and
%     predictive-mask arrays; St the mutable counter st(Nodes, Hits, NodesLeft,
%     Deadline); Delta the bits of the instances added since the cell was last built (0
%     in a full build); Mode `frame` (search shallowest: a cell that keeps its own label
%     is a copy of itself, see child_leaf/5) or `paper`; MaxDepth the search's.

%   learn_cell(+Ix, +Tag, +Cell, +Opts, +NewBit, +St, -Outcome)
learn_cell(Ix, Tag, Cell, Opts, NewBit, St, Outcome) :-
    leaf_mode(Opts.search, Mode),
    cell_ctx(Ix, Tag, Cell, NewBit, St, Mode, Ctx),
    nb_setarg(15, Ctx, Opts.max_depth),
    arg(2, Ix, Count),
    All is (1 << (Count + 1)) - 2,
    (   Count =:= 0
    ->  Outcome = failed
    ;   arg(5, Ctx, Classes),
        node_classes(Classes, All, 1, SC),
        child_leaf(All, SC, Ctx, Leaf, _),
        (   Leaf \== node
        ->  Outcome = tree(leaf(Leaf))
        ;   set_budget(St, Opts),
            catch(search_root(Opts.search, All, Opts.max_depth, Ctx, Res),
                  lead1_budget(Why), Res = exhausted(Why)),
            (   Res = tree(T) -> Outcome = tree(T)
            ;   Res == fail -> Outcome = failed
            ;   Outcome = Res
            )
        )
    ).

leaf_mode(shallowest, frame) :- !.
leaf_mode(_, paper).

cell_ctx(Ix, Tag, Cell, NewBit, St, Mode, Ctx) :-
    Ix = ix(_, Count, NCells, NAttrs, Attrs, Nexts, Cls, PMs, IMs, _, Ones, NEs),
    arg(Cell, Nexts, Classes),
    arg(Cell, Cls, CL),
    arg(Cell, PMs, PM),
    arg(Cell, NEs, NE0),
    (   NE0 = ne(Count, NotE)
    ->  true
    ;   NE0 = ne(C0, NotE0)
    ->  C1 is C0 + 1,
        NotE0 =.. [e|NEl0],
        new_predictive(C1, Count, NCells, PM, Clear),
        maplist(clear_bits, NEl0, Clear, NEl),
        NotE =.. [e|NEl],
        nb_setarg(Cell, NEs, ne(Count, NotE))
    ;   not_predictive(NCells, Attrs, Classes, NotE),
        nb_setarg(Cell, NEs, ne(Count, NotE))
    ),
    Ctx = ctx(Cell, NAttrs, NCells, Attrs, Classes, NotE, CL, Tag, St, NewBit, Mode, PM,
              IMs, Ones, 2).

set_budget(St, Opts) :-
    B = Opts.node_budget,
    (   B == inf -> Left = inf ; Left = B ),
    nb_setarg(3, St, Left),
    TL = Opts.time_limit,
    (   TL == inf -> D = inf ; get_time(Now), D is Now + TL ),
    nb_setarg(4, St, D).

search_root(paper, S, Max, Ctx, Res) :-
    solve(S, Max, [], Ctx, Res).
search_root(shallowest, S, Max, Ctx, Res) :-
    shallowest(1, Max, S, Ctx, Res).
search_root(shallowest_plain, S, Max, Ctx, Res) :-
    shallowest(1, Max, S, Ctx, Res).

shallowest(L, Max, S, Ctx, Res) :-
    (   L > Max
    ->  Res = fail
    ;   solve(S, L, [], Ctx, Res0),
        (   Res0 == fail
        ->  L1 is L + 1,
            shallowest(L1, Max, S, Ctx, Res)
        ;   Res = Res0
        )
    ).

%   new_predictive(+I, +Count, +NCells, +PM, -Clear): Clear lists, for every cell j, the
%   bits of the instances I..Count whose cell j equals their class (PM's masks)
new_predictive(I, Count, NCells, PM, Clear) :-
    length(Z, NCells), maplist(=(0), Z),
    Clear0 =.. [c|Z],
    forall(between(I, Count, K),
           ( arg(K, PM, M), KBit is 1 << K,
             forall(mask_member(M, J),
                    ( arg(J, Clear0, C0), C1 is C0 \/ KBit, nb_setarg(J, Clear0, C1) )) )),
    Clear0 =.. [c|Clear].

mask_member(M, J) :-
    M =\= 0,
    J0 is lsb(M),
    (   J = J0
    ;   M1 is M xor (1 << J0),
        mask_member(M1, J)
    ).

clear_bits(NE0, C, NE) :- NE is NE0 /\ \ C.

not_predictive(NCells, Attrs, Classes, NotE) :-
    numlist_or_empty(NCells, Js),
    maplist(ne_bits(Attrs, Classes), Js, NEs),
    NotE =.. [e|NEs].

ne_bits(Attrs, Classes, J, NE) :-
    arg(J, Attrs, VB),
    foldl(pred_bits(Classes), VB, 0, E),
    NE is \ E.

pred_bits(Classes, V-B, E0, E) :-
    (   memberchk(V-C, Classes) -> E is E0 \/ (B /\ C) ; E = E0 ).

%   node_classes(+Classes, +S, +Bit0, -SC): the classes present in S as c(K, Bits, Bit),
%   Bits restricted to S, Bit a distinct power of two per class (for coverage masks)
node_classes([], _, _, []).
node_classes([K-B|T], S, Bit, SC) :-
    X is S /\ B,
    (   X =:= 0
    ->  SC = SC1, Bit1 = Bit
    ;   SC = [c(K, X, Bit)|SC1], Bit1 is Bit << 1
    ),
    node_classes(T, S, Bit1, SC1).

%   child_leaf(+S, +SC, +Ctx, -Leaf, -CM): Leaf is class(K) (CM its class bit), copy(J)
%   or node (CM 0: their class masks are found by utility/4 when needed)
child_leaf(S, SC, Ctx, Leaf, CM) :-
    arg(7, Ctx, CL),
    I0 is lsb(S),
    arg(I0, CL, K0),
    memberchk(c(K0, B0, Bit0), SC),
    (   arg(11, Ctx, frame), own_predictive(S, Ctx, J)
    ->  Leaf = copy(J), CM = 0
    ;   S /\ B0 =:= S
    ->  Leaf = class(K0), CM = Bit0
    ;   predictive(S, I0, Ctx, J)
    ->  Leaf = copy(J), CM = 0
    ;   Leaf = node, CM = 0
    ).

own_predictive(S, Ctx, Cell) :-
    arg(1, Ctx, Cell),
    arg(3, Ctx, NCells),
    Cell =< NCells,
    arg(6, Ctx, NotE),
    arg(Cell, NotE, NE),
    S /\ NE =:= 0.

%   the lowest cell J whose value equals the class on every instance of S (S impure,
%   I0 its lowest instance): candidates from the masks of three instances, then checked
predictive(S, I0, Ctx, J) :-
    arg(12, Ctx, PM),
    arg(I0, PM, M0),
    M0 =\= 0,
    S1 is S xor (1 << I0),
    I1 is lsb(S1),
    arg(I1, PM, M1),
    C1 is M0 /\ M1,
    C1 =\= 0,
    S2 is S1 xor (1 << I1),
    (   S2 =:= 0
    ->  J is lsb(C1)
    ;   I2 is lsb(S2),
        arg(I2, PM, M2),
        C2 is C1 /\ M2,
        C2 =\= 0,
        (   C2 /\ (C2 - 1) =:= 0, S2 /\ (S2 - 1) =:= 0
        ->  J is lsb(C2)
        ;   arg(6, Ctx, NotE),
            first_predictive(C2, S2, NotE, J)
        )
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

%   solve(+S, +R, +Path, +Ctx, -Res): S a non-leaf subset, R the remaining depth, Path
%   the tests from the root to it (J-V pairs, the last first); Res is tree(T) or fail
solve(S, R, Path, Ctx, Res) :-
    (   R =:= 0
    ->  Res = fail
    ;   arg(8, Ctx, Tag), arg(1, Ctx, Cell),
        (   memo(Tag, Cell, R, S, Res0)
        ->  hit(Ctx), Res = Res0
        ;   inherited_failure(S, R, Ctx)
        ->  hit(Ctx), Res = fail,
            assertz(memo(Tag, Cell, R, S, fail))
        ;   expand(S, R, Path, Ctx, Res),
            assertz(memo(Tag, Cell, R, S, Res))
        )
    ).

%   an update's new instance X: S \ {X} had no tree within R, so S has none
inherited_failure(S, R, Ctx) :-
    before_update(S, Ctx, S0, Tag, Cell),
    memo(Tag, Cell, R0, S0, fail),
    R0 >= R,
    !.

%   before_update(+S, +Ctx, -S0, -Tag, -Cell): S holds instances added since the cell's
%   last build; S0 is S without them (the subset that build may have solved).
before_update(S, Ctx, S0, Tag, Cell) :-
    arg(10, Ctx, Delta),
    Delta =\= 0,
    S /\ Delta =\= 0,
    S0 is S /\ \ Delta,
    arg(8, Ctx, Tag), arg(1, Ctx, Cell).

hit(Ctx) :-
    arg(9, Ctx, St),
    arg(2, St, H0), H is H0 + 1, nb_setarg(2, St, H).

tick(Ctx) :-
    arg(9, Ctx, St),
    St = st(N0, _, Left, Deadline),
    N is N0 + 1,
    nb_setarg(1, St, N),
    (   Left == inf -> true
    ;   Left =< 0 -> throw(lead1_budget(nodes))
    ;   Left1 is Left - 1, nb_setarg(3, St, Left1)
    ),
    (   Deadline == inf -> true
    ;   get_time(Now), Now > Deadline -> throw(lead1_budget(time))
    ;   true
    ).

%   expand(+S, +R, +Ctx, -Res): one node of the search. At R = 1 every child must be a
%   leaf, and the attributes that can still do that are kept as memo_open/4: an
%   attribute with a non-leaf child on S has one on every superset of S (impure and
%   non-predictive stays so), as has one pruned by a conflicting pair, so an update's
%   S + {new} need only try the attributes still open on S.
expand(S, R, Path, Ctx, Res) :-
    tick(Ctx),
    arg(5, Ctx, Classes),
    node_classes(Classes, S, 1, SC),
    arg(2, Ctx, NAttrs),
    (   R =:= 1
    ->  (   open_before(S, Ctx, Open0)
        ->  Allowed = Open0
        ;   conflict_pruned(SC, Ctx, Pruned),
            arg(14, Ctx, Ones),
            Allowed is (Ones \/ (1 << (4 * NAttrs))) /\ \ Pruned
        ),
        candidates_in(Allowed, S, SC, R, Ctx, Cands, 0, Open),
        arg(8, Ctx, Tag), arg(1, Ctx, Cell),
        assertz(memo_open(Tag, Cell, S, Open))
    ;   node_kids(S, SC, Path, R, Ctx, Cands, Key)
    ),
    keysort(Cands, Ordered),
    R1 is R - 1,
    try_candidates(Ordered, S, R1, Path, Ctx, Res, 0, Failed),
    (   R > 1, Failed =\= 0, Key \== none
    ->  record_failed(Key, R, S, Failed)
    ;   true
    ).

%   record_failed(+Key, +R, +S, +Failed): the attributes of Failed (attribute J at bit
%   J) have no tree within R on S, so none on any superset of S at the same tests
%   (a non-leaf child that fails only grows): node_kids/7 leaves them out there
record_failed(Key, R, S, Failed) :-
    (   retract(path_failed(Key, R, _, F0)) -> true ; F0 = 0 ),
    F is F0 \/ Failed,
    assertz(path_failed(Key, R, S, F)).

%   the attributes known to fail on S at depth R or more (Skip), and those known to
%   fail at the most depth the path can have (Drop: their children are not needed)
path_skip(Key, S, R, MaxR, Skip, Drop) :-
    (   Key == none
    ->  Skip = 0, Drop = 0
    ;   aggregate_all(bag(R0-F), ( path_failed(Key, R0, Sf, F), Sf /\ \ S =:= 0 ), RFs),
        foldl(failed_from(R), RFs, 0, Skip),
        foldl(failed_from(MaxR), RFs, 0, Drop)
    ).

failed_from(R, R0-F, A0, A) :-
    (   R0 >= R -> A is A0 \/ F ; A = A0 ).

open_before(S, Ctx, Open) :-
    before_update(S, Ctx, S0, Tag, Cell),
    memo_open(Tag, Cell, S0, Open),
    !.

%   node_kids(+S, +SC, +Path, +R, +Ctx, -Cands, -Key): the candidates NU-cand(J,
%   Branches, Other) of S at remaining depth R >= 2 (unordered; Branches without their
%   instance sets: solve_branches/6 finds them again), and the key of the node's split
%   state. The state, recorded under Key as ss(S, Kids, Cands, Skip): Kids k(L1, ..., Lm), Lj
%   the children ch(V, 0, Leaf, 0) of every value V of attribute j on S (value order;
%   one child, S itself, for an attribute with a single value on S; `failed` for an
%   attribute dropped, see below), Cands c(C1, ..., Cm), Cj attribute j's candidate or
%   `none`. The state of the node last expanded at Path (a subset S0 of S: the same
%   tests on fewer instances) is brought up to date with the instances of S \ S0 only
%   (change_children/10): a child's leaf depends on its instances only, a non-leaf
%   child stays one when instances are added, and an attribute's utility and `other`
%   group stay the same when its changed children keep their leaf and classes and take
%   part in no group of identical leaves. Attributes that failed at Path on a subset of
%   S at depth R or more (record_failed/4) are no candidates; those that failed at the
%   most depth Path can have are no longer kept.
node_kids(S, SC, Path, R, Ctx, Cands, Key) :-
    arg(8, Ctx, Tag), arg(1, Ctx, Cell),
    arg(2, Ctx, NAttrs),
    state_key(Ctx, Tag, Cell, Path, Key),
    arg(15, Ctx, Max),
    length(Path, Depth),
    MaxR is Max - Depth,
    path_skip(Key, S, R, MaxR, Skip, Drop),
    (   Key \== none,
        recorded(Key, ss(S0, Kids0, CT0, Skip0), Ref0),
        S0 /\ \ S =:= 0
    ->  D is S xor S0,
        (   D =:= 0, Skip0 =:= Skip
        ->  CT = CT0
        ;   popcount(D) =< 16
        ->  delta_instances(D, Ctx, Xs),
            update_kids(1, NAttrs, Kids0, CT0, Xs, S0, S, SC, Skip-Drop, Ctx, KL, CL, CL0),
            CT =.. [c|CL],
            erase(Ref0), record_stripped(Key, S, KL, CL0, Skip)
        ;   scratch_kids(1, NAttrs, S, SC, Skip-Drop, Ctx, KL, CL),
            CT =.. [c|CL],
            erase(Ref0), record_state(Key, S, KL, CL, Skip)
        )
    ;   scratch_kids(1, NAttrs, S, SC, Skip-Drop, Ctx, KL, CL),
        CT =.. [c|CL],
        (   Key == none
        ->  true
        ;   forall(recorded(Key, _, Ref), erase(Ref)),
            record_state(Key, S, KL, CL, Skip)
        )
    ),
    CT =.. [_|CL1],
    exclude(==(none), CL1, Cands).

%   the recorded-database key of the split state of Path (kept in state_key/2 for
%   forget_memo/1), or `none`: a full build (no instance added since a last build) keeps
%   no split states, as it would not use them
state_key(Ctx, Tag, Cell, Path, Key) :-
    (   ( Tag == none ; arg(10, Ctx, 0) )
    ->  Key = none
    ;   format(atom(Key), 'lead1_tree_ss_~q_~q_~q', [Tag, Cell, Path]),
        (   state_key(Tag, Key) -> true ; assertz(state_key(Tag, Key)) )
    ).

%   the state (Skip: the attributes left out of its candidates) is recorded without the children's instance sets (S /\ B again when
%   used): a small term to copy
record_state(Key, S, KL, CL, Skip) :-
    maplist(strip_kids, KL, KL0),
    maplist(strip_cand, CL, CL0),
    record_stripped(Key, S, KL0, CL0, Skip).

record_stripped(Key, S, KL, CL, Skip) :-
    Kids =.. [k|KL],
    CT =.. [c|CL],
    recordz(Key, ss(S, Kids, CT, Skip)).

strip_ch(ch(V, _, Leaf, _), ch(V, 0, Leaf, 0)).

strip_kids(failed, failed) :- !.
strip_kids(L, L0) :- maplist(strip_ch, L, L0).

strip_cand(none, none).
strip_cand(NU-cand(J, Bs, O), NU-cand(J, Bs0, O0)) :-
    maplist(strip_ch, Bs, Bs0),
    (   O == none -> O0 = none ; strip_ch(O, O0) ).

%   the instances of D as im(Action, Packed, Percept) terms
delta_instances(D, Ctx, Xs) :-
    (   D =:= 0
    ->  Xs = []
    ;   I is lsb(D),
        arg(13, Ctx, IMs),
        arg(I, IMs, X),
        Xs = [X|Xs1],
        D1 is D xor (1 << I),
        delta_instances(D1, Ctx, Xs1)
    ).

scratch_kids(J, NAttrs, S, SC, SD, Ctx, KL, CL) :-
    (   J > NAttrs
    ->  KL = [], CL = []
    ;   SD = Skip-Drop,
        (   Drop /\ (1 << J) =\= 0
        ->  L = failed, C = none
        ;   arg(4, Ctx, Attrs),
            arg(J, Attrs, VB),
            all_children(VB, S, SC, Ctx, L),
            (   Skip /\ (1 << J) =\= 0
            ->  C = none
            ;   kid_candidate(L, J, SC, C)
            )
        ),
        KL = [L|KL1], CL = [C|CL1],
        J1 is J + 1,
        scratch_kids(J1, NAttrs, S, SC, SD, Ctx, KL1, CL1)
    ).

kid_candidate(Children, J, SC, C) :-
    (   Children = [_, _|_]
    ->  aggregate_other(Children, Branches, Other),
        utility(Branches, Other, SC, U),
        NU is -U,
        C = NU-cand(J, Branches, Other)
    ;   C = none
    ).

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

update_kids(J, NAttrs, Kids0, CT0, Xs, S0, S, SC, SD, Ctx, KL, CL, CLs) :-
    (   J > NAttrs
    ->  KL = [], CL = [], CLs = []
    ;   SD = Skip-Drop,
        arg(J, Kids0, Old),
        (   Drop /\ (1 << J) =\= 0
        ->  L = failed, C = none, C0s = none
        ;   arg(4, Ctx, Attrs),
            arg(J, Attrs, VB),
            (   Old == failed
            ->  all_children(VB, S, SC, Ctx, LF),
                maplist(strip_ch, LF, L),
                Keep0 = false
            ;   arg(3, Ctx, NCells),
                changed_values(Xs, J, NCells, CV0),
                sort(CV0, CV),
                change_children(CV, VB, Old, S0, S, SC, Ctx, true, Keep0, L)
            ),
            arg(J, CT0, C0),
            (   Skip /\ (1 << J) =\= 0
            ->  C = none, C0s = none
            ;   Keep0 == true, C0 \== none,
                unique_changed(CV, L)
            ->  C = C0, C0s = C0
            ;   fill_sv(L, S, VB, SC, LF1),
                kid_candidate(LF1, J, SC, C),
                strip_cand(C, C0s)
            )
        ),
        KL = [L|KL1], CL = [C|CL1], CLs = [C0s|CLs1],
        J1 is J + 1,
        update_kids(J1, NAttrs, Kids0, CT0, Xs, S0, S, SC, SD, Ctx, KL1, CL1, CLs1)
    ).

changed_values([], _, _, []).
changed_values([im(A, _, P)|T], J, NCells, [V|Vs]) :-
    (   J =< NCells -> arg(J, P, V) ; V = A ),
    changed_values(T, J, NCells, Vs).

%   change_children(+CV, +VB, +Old, +S0, +S, +SC, +Ctx, +Keep0, -Keep, -L): the
%   children of S (without their instance sets) from those of S0 (Old): only the
%   values CV the new instances take change. Keep stays true while every changed
%   child existed on S0 and keeps its leaf and its classes.
change_children([], _, Old, _, _, _, _, K, K, Old).
change_children([V|Vs], VB, Old, S0, S, SC, Ctx, K0, K, L) :-
    memberchk(V-B, VB),
    Sv is S /\ B,
    (   Sv =:= S
    ->  L = [ch(V, 0, node, 0)], K = false
    ;   (   memberchk(ch(V, _, OLeaf, _), Old)
        ->  (   OLeaf == node
            ->  Leaf = node
            ;   child_leaf(Sv, SC, Ctx, Leaf, _)
            ),
            (   K0 == true, Leaf == OLeaf,
                (   Leaf = class(_)
                ->  true
                ;   OSv is S0 /\ B,
                    same_classes(OSv, Sv, Ctx)
                )
            ->  K1 = true
            ;   K1 = false
            ),
            replace_child(Old, V, Leaf, Old1)
        ;   child_leaf(Sv, SC, Ctx, Leaf, _),
            K1 = false,
            insert_child(Old, V, Leaf, Old1)
        ),
        change_children(Vs, VB, Old1, S0, S, SC, Ctx, K1, K, L)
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

%   every changed child is a non-leaf or a leaf no other child has (so in no group of
%   identical leaves: the `other` group and the utility stay)
unique_changed([], _).
unique_changed([V|Vs], L) :-
    memberchk(ch(V, _, Leaf, _), L),
    (   Leaf == node -> true ; unique_leaf(L, V, Leaf) ),
    unique_changed(Vs, L).

%   the children's instance sets, and the class bits (in SC) of the class leaves
fill_sv([], _, _, _, []).
fill_sv([ch(V, _, Leaf, _)|T], S, VB, SC, [ch(V, Sv, Leaf, CM)|T1]) :-
    memberchk(V-B, VB),
    Sv is S /\ B,
    (   Leaf = class(K) -> memberchk(c(K, _, CM), SC) ; CM = 0 ),
    fill_sv(T, S, VB, SC, T1).

%   the instances Sv adds to OSv are all of classes OSv has
same_classes(OSv, Sv, Ctx) :-
    New is Sv xor OSv,
    arg(7, Ctx, CL),
    arg(5, Ctx, Classes),
    same_classes_(New, OSv, CL, Classes).

same_classes_(New, OSv, CL, Classes) :-
    (   New =:= 0
    ->  true
    ;   I is lsb(New),
        arg(I, CL, K),
        memberchk(K-B, Classes),
        OSv /\ B =\= 0,
        New1 is New xor (1 << I),
        same_classes_(New1, OSv, CL, Classes)
    ).

%   no child of L but that of V has leaf Leaf
unique_leaf(L, V, Leaf) :-
    \+ ( member(ch(W, _, Leaf1, _), L), W \== V, Leaf1 == Leaf ).

%   candidates_in(+Allowed, +S, +SC, +R, +Ctx, -Cands, +Open0, -Open): candidates/7 at
%   R = 1 for the attributes in Allowed (attribute J at bit 4J); Open adds those that
%   were not ruled out (all children leaves, or a single value on S)
candidates_in(Allowed, S, SC, R, Ctx, Cands, Open0, Open) :-
    (   Allowed =:= 0
    ->  Cands = [], Open = Open0
    ;   J is lsb(Allowed) >> 2,
        JBit is 1 << (4 * J),
        arg(4, Ctx, Attrs),
        arg(J, Attrs, VB),
        (   split_children(VB, S, SC, R, Ctx, Children)
        ->  Open1 is Open0 \/ JBit,
            (   Children = [_, _|_]
            ->  aggregate_other(Children, Branches, Other),
                utility(Branches, Other, SC, U),
                NU is -U,
                Cands = [NU-cand(J, Branches, Other)|Cands1]
            ;   Cands = Cands1
            )
        ;   Open1 = Open0, Cands = Cands1
        ),
        Allowed1 is Allowed xor JBit,
        candidates_in(Allowed1, S, SC, R, Ctx, Cands1, Open1, Open)
    ).

%   conflict_pruned(+SC, +Ctx, -Pruned): at remaining depth 1 every child must be a
%   leaf. Two instances of different classes with no common predictive cell can share
%   no leaf, so no attribute on which they agree can split this node: Pruned is the
%   bitmask of those attributes, over pairs of the lowest instances of every class.
conflict_pruned(SC, Ctx, Pruned) :-
    findall(I, ( member(c(_, B, _), SC), I is lsb(B) ), Reps),
    arg(12, Ctx, PM),
    arg(13, Ctx, IMs),
    arg(2, Ctx, NAttrs),
    arg(14, Ctx, Ones),
    conflict_pairs(Reps, PM, IMs, NAttrs-Ones, 0, Pruned).

conflict_pairs([], _, _, _, P, P).
conflict_pairs([X|Xs], PM, IMs, NA, P0, P) :-
    arg(X, PM, MX),
    arg(X, IMs, IX),
    foldl(conflict_with(MX, IX, PM, IMs, NA), Xs, P0, P1),
    conflict_pairs(Xs, PM, IMs, NA, P1, P).

conflict_with(MX, IX, PM, IMs, NA, Y, P0, P) :-
    arg(Y, PM, MY),
    (   MX /\ MY =:= 0
    ->  arg(Y, IMs, IY),
        agree_mask(IX, IY, NA, A),
        P is P0 \/ A
    ;   P = P0
    ).

%   the attributes on which two instances agree (attribute J at bit 4J): cells with the
%   same label, found with a few operations on the packed percepts (a nibble is zero in
%   their xor), and the action (none in a plain sample set, which has no action)
agree_mask(im(AX, CX, PX), im(AY, CY, PY), NA-Ones, A) :-
    (   CX \== none, CY \== none
    ->  Z is CX xor CY,
        T is Z \/ (Z >> 1) \/ (Z >> 2) \/ (Z >> 3),
        A0 is Ones /\ \ T
    ;   functor(PX, _, N),
        agree_cells(1, N, PX, PY, 0, A0)
    ),
    (   AX == AY, AX \== none -> A is A0 \/ (1 << (4 * NA)) ; A = A0 ).

agree_cells(J, N, PX, PY, A0, A) :-
    (   J > N
    ->  A = A0
    ;   arg(J, PX, V), arg(J, PY, W),
        ( V == W -> A1 is A0 \/ (1 << (4 * J)) ; A1 = A0 ),
        J1 is J + 1,
        agree_cells(J1, N, PX, PY, A1, A)
    ).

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
        group_pairs_by_key(Sorted, Groups),
        best_group(Groups, none, Best)
    ;   Best = none
    ),
    (   Best = g(_, _, _, Leaf, Members)
    ->  exclude(member_of(Members), Children, Branches),
        or_members(Members, 0, SvU, 0, CM),
        Other = ch(other, SvU, Leaf, CM)
    ;   Branches = Children,
        Other = none
    ).

leaf_keyed([], []).
leaf_keyed([Ch|T], L) :-
    Ch = ch(_, _, Leaf, _),
    (   Leaf == node -> L = L1 ; L = [Leaf-Ch|L1] ),
    leaf_keyed(T, L1).

or_members([], S, S, CM, CM).
or_members([ch(_, Sv, _, C)|T], S0, S, CM0, CM) :-
    S1 is S0 \/ Sv, CM1 is CM0 \/ C,
    or_members(T, S1, S, CM1, CM).

member_of(Members, ch(V, _, _, _)) :-
    memberchk(ch(V, _, _, _), Members).

%   the largest group (values), then most instances, then smallest first value
best_group([], Best, Best).
best_group([Leaf-Members|Gs], Best0, Best) :-
    (   Members = [ch(V1, _, _, _), _|_]
    ->  length(Members, N),
        foldl([ch(_, Sv, _, _), I0, I]>>(I is I0 + popcount(Sv)), Members, 0, Inst),
        G = g(N, Inst, V1, Leaf, Members),
        (   Best0 == none -> Best1 = G
        ;   better_group(G, Best0) -> Best1 = G
        ;   Best1 = Best0
        )
    ;   Best1 = Best0
    ),
    best_group(Gs, Best1, Best).

better_group(g(N, I, V, _, _), g(N0, I0, V0, _, _)) :-
    (   N > N0 -> true
    ;   N =:= N0, I > I0 -> true
    ;   N =:= N0, I =:= I0, V @< V0
    ).

%   utility(+Branches, +Other, +SC, -U): formula (2) on the aggregated children.
%   Only classes some leaf child covers (LC) contribute; a class covered by non-leaf
%   children only adds 0. K_k + P_k counts the leaves whose class mask has k, N_k the
%   non-leaf children covering k (their masks computed here, over LC only).
utility(Branches, Other, SC, U) :-
    (   Other == none -> Kids = Branches ; Kids = [Other|Branches] ),
    leaf_masks(Kids, SC, 0, LC, Masks),
    (   LC =:= 0
    ->  U = 0
    ;   node_masks(Masks, SC, LC, Masks1),
        class_utilities(LC, Masks1, 0, U)
    ).

%   the kids as l(CM) (a leaf, CM its classes) or n(Sv) (a non-leaf); LC the union of
%   the leaves' classes
leaf_masks([], _, LC, LC, []).
leaf_masks([ch(_, Sv, Leaf, CM0)|T], SC, LC0, LC, [M|Ms]) :-
    (   Leaf == node -> M = n(Sv), LC1 = LC0
    ;   Leaf = class(_) -> M = l(CM0), LC1 is LC0 \/ CM0
    ;   coverage(SC, Sv, 0, CM), M = l(CM), LC1 is LC0 \/ CM
    ),
    leaf_masks(T, SC, LC1, LC, Ms).

%   n(Sv) replaced by n(CM), CM over the classes in LC only
node_masks([], _, _, []).
node_masks([M0|T], SC, LC, [M|Ms]) :-
    (   M0 = n(Sv)
    ->  coverage_in(SC, Sv, LC, 0, NM), M = n(NM)
    ;   M = M0
    ),
    node_masks(T, SC, LC, Ms).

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

class_utilities(LC, Masks, U0, U) :-
    (   LC =:= 0
    ->  U = U0
    ;   Bit is 1 << lsb(LC),
        kpn(Masks, Bit, 0, KP, 0, N),
        U1 is U0 + KP rdiv (KP + N),
        LC1 is LC xor Bit,
        class_utilities(LC1, Masks, U1, U)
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

try_candidates([], _, _, _, _, fail, F, F).
try_candidates([_-cand(J, Branches, Other)|Cs], S, R1, Path, Ctx, Res, F0, F) :-
    (   solve_branches(Branches, S, R1, [J|Path], Ctx, Bs)
    ->  attr_name(J, Ctx, Attr),
        (   Other = ch(_, _, Leaf, _) -> OT = leaf(Leaf) ; OT = none ),
        Res = tree(split(Attr, Bs, OT)),
        F = F0
    ;   F1 is F0 \/ (1 << J),
        try_candidates(Cs, S, R1, Path, Ctx, Res, F1, F)
    ).

%   every non-leaf child solved one level deeper, the largest first (the likeliest to
%   fail: the order changes nothing but the work), then the branches in value order.
%   A non-leaf child's instances are found again (a candidate kept in a split state
%   does not hold them).
solve_branches(Branches, S, R1, JPath, Ctx, Bs) :-
    JPath = [J|_],
    arg(4, Ctx, Attrs),
    arg(J, Attrs, VB),
    node_children(Branches, S, VB, Keyed),
    (   Keyed = [_, _|_]
    ->  keysort(Keyed, Sorted)
    ;   Sorted = Keyed
    ),
    solve_nodes(Sorted, R1, JPath, Ctx, Solved),
    maplist(branch_tree(Solved), Branches, Bs).

node_children([], _, _, []).
node_children([ch(V, _, Leaf, _)|T], S, VB, L) :-
    (   Leaf == node
    ->  memberchk(V-B, VB),
        Sv is S /\ B,
        K is -popcount(Sv), L = [K-(V-Sv)|L1]
    ;   L = L1
    ),
    node_children(T, S, VB, L1).

solve_nodes([], _, _, _, []).
solve_nodes([_-(V-Sv)|T], R1, JPath, Ctx, [V-Tree|Ts]) :-
    JPath = [J|Path],
    solve(Sv, R1, [J-V|Path], Ctx, Res),
    Res = tree(Tree),
    solve_nodes(T, R1, JPath, Ctx, Ts).

branch_tree(Solved, ch(V, _, Leaf, _), V-Tree) :-
    (   Leaf == node -> memberchk(V-Tree, Solved) ; Tree = leaf(Leaf) ).

attr_name(J, Ctx, Attr) :-
    arg(3, Ctx, NCells),
    (   J =< NCells -> Attr = cell(J) ; Attr = action ).

                 /*******************************
                 *          PREDICTION          *
                 *******************************/

%!  predict_percept(+Model:atom, +Percept:list, +Action:atom, -Next:list) is det.
%
%   The whole predicted next percept: for every cell its tree's label, or the atom
%   `unknown` where the cell has no tree or its tree meets a value it has no branch for.
predict_percept(Model, Percept, Action, Next) :-
    PT =.. [p|Percept],
    predict_cells(Percept, 1, Model, PT, Action, Next).

predict_cells([], _, _, _, _, []).
predict_cells([_|T], C, Model, PT, A, [V|Vs]) :-
    (   model_tree(Model, C, Tree)
    ->  tree_prediction(Tree, PT, A, V)
    ;   V = unknown
    ),
    C1 is C + 1,
    predict_cells(T, C1, Model, PT, A, Vs).

%!  predict_percepts(+Model:atom, +Queries:list, -Nexts:list) is det.
%
%   predict_percept/4 for every `[Percept, Action]` of Queries (one bridge call for many).
predict_percepts(Model, Queries, Nexts) :-
    maplist(predict_query(Model), Queries, Nexts).

predict_query(Model, [P, A], N) :-
    predict_percept(Model, P, A, N).

%!  predict_cell(+Model:atom, +Cell:integer, +Percept:list, +Action:atom, -Label) is det.
%
%   One cell's prediction (`unknown` as in predict_percept/4).
predict_cell(Model, Cell, Percept, Action, V) :-
    (   model_tree(Model, Cell, Tree)
    ->  PT =.. [p|Percept],
        tree_prediction(Tree, PT, Action, V)
    ;   V = unknown
    ).

%!  tree_prediction(+Tree, +Percept:compound, +Action:atom, -Label) is det.
%
%   Walk Tree on a percept given as a compound (arg J = cell J): the leaf's label, or
%   `unknown` for a value with neither a branch nor an `other` branch.
tree_prediction(leaf(L), P, _, V) :-
    leaf_value(L, P, V).
tree_prediction(split(Attr, Bs, O), P, A, V) :-
    (   Attr = cell(J) -> arg(J, P, X) ; X = A ),
    (   memberchk(X-Sub, Bs)
    ->  tree_prediction(Sub, P, A, V)
    ;   O == none
    ->  V = unknown
    ;   tree_prediction(O, P, A, V)
    ).

leaf_value(class(K), _, K).
leaf_value(copy(J), P, V) :- arg(J, P, V).

%!  model_consistent(+Model:atom, -Violations:list) is det.
%
%   Every stored instance against every tree of Model: Violations lists `[Cell, Id]`
%   for each tree whose prediction differs from the instance's next label (it should be
%   empty: trees are consistent with every instance they were learned from).
model_consistent(Model, Violations) :-
    findall([Cell, Id],
            ( model_tree(Model, Cell, T),
              experience_instance(Model, Id, P, A, N),
              tree_prediction(T, P, A, V),
              \+ arg(Cell, N, V) ),
            Violations).

%!  tree_depth(+Tree, -Depth:integer) is det.
%
%   The number of tests on Tree's longest path (0 for a leaf).
tree_depth(leaf(_), 0).
tree_depth(split(_, Bs, O), D) :-
    pairs_values(Bs, Ts0),
    (   O == none -> Ts = Ts0 ; Ts = [O|Ts0] ),
    maplist(tree_depth, Ts, Ds),
    max_list([0|Ds], D0),
    D is D0 + 1.

%!  tree_leaves(+Tree, -Count:integer) is det.
%
%   The number of leaves of Tree.
tree_leaves(leaf(_), 1).
tree_leaves(split(_, Bs, O), N) :-
    foldl([_-T, N0, N1]>>(tree_leaves(T, L), N1 is N0 + L), Bs, 0, NB),
    (   O == none -> N = NB ; tree_leaves(O, NO), N is NB + NO ).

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
    check_option(search, Search0),
    (   Search0 == shallowest -> Search = shallowest_plain ; Search = Search0 ),
    rows_index(Rows, Ix),
    gensym(lead1_rows_, Tag),
    new_counter(St),
    Opts = _{search:Search, max_depth:Max, node_budget:inf, time_limit:inf},
    setup_call_cleanup(
        true,
        learn_cell(Ix, Tag, 1, Opts, 0, St, Out),
        forget_memo(Tag)),
    (   Out = tree(T) -> Tree = T ; Tree = none ).

%!  rows_utilities(+Rows:list, -Ranking:list) is det.
%
%   The utility U (formula 2) of splitting the whole sample set Rows (as rows_tree/3)
%   on every attribute taking two or more values, as `J-U` pairs best first (ties by
%   index); U is exact (an integer or a rational such as 3r2).
rows_utilities(Rows, Ranking) :-
    rows_index(Rows, Ix),
    new_counter(St),
    cell_ctx(Ix, none, 1, 0, St, paper, Ctx),
    arg(2, Ix, Count),
    arg(2, Ctx, NAttrs),
    arg(5, Ctx, Classes),
    All is (1 << (Count + 1)) - 2,
    node_classes(Classes, All, 1, SC),
    scratch_kids(1, NAttrs, All, SC, 0-0, Ctx, _, CL),
    exclude(==(none), CL, Cands),
    keysort(Cands, Sorted),
    maplist([NU-cand(J, _, _), J-U]>>(U is -NU), Sorted, Ranking).

%   rows as an index with one target "cell" (the class) and no action attribute
rows_index(Rows, Ix) :-
    must_be(list, Rows),
    Rows = [Vs0-_|_],
    length(Vs0, NCells),
    findall(Id-t(P, none, n(C)),
            ( nth1(Id, Rows, Vs-C), P =.. [p|Vs] ),
            Insts),
    length(Insts, Count),
    build_index(Insts, 0, Count, NCells, NCells, 1, Ix).
