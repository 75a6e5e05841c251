/*  LEAD1 world-model learner: the public face (docs/reconstruction.md#the-learner).
*/
:- module(tree,
          [ learn_model/2,              % +Model, +Options
            update_model/5,             % +Model, +Percept, +Action, +Next, -Rebuilt
            set_model_options/2,        % +Model, +Options
            predict_percept/4,          % +Model, +Percept, +Action, -Next
            predict_cell/5,             % +Model, +Cell, +Percept, +Action, -Label
            predict_percepts/3,         % +Model, +Queries, -Nexts
            model_tree/3,               % ?Model, ?Cell, ?Tree
            searched_tree/3,            % ?Model, ?Cell, ?Tree
            model_option/3,             % ?Model, ?Key, ?Value
            model_stats/2,              % +Model, -Dict
            model_consistent/2,         % +Model, -Violations
            clear_model/1,              % +Model
            set_model_trees/2,          % +Model, +CellTreePairs
            model_generation/2,         % +Model, -Generation
            tree_array/3,               % +Model, +N, -Trees
            changed_cells/3             % +Model, +Generation0, -Cells
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(option)).
:- use_module(library(error)).
:- use_module(library(aggregate)).
:- use_module('../experience').
:- use_module(tree_index).
:- use_module(tree_search).
:- use_module(tree_reuse).
:- use_module(tree_alike).
:- use_module(tree_relative).
:- use_module('../vocabulary', []).
:- reexport(tree_reuse, [clear_memo/1]).                % +Model
:- reexport(tree_predict, [tree_prediction/4,           % +Tree, +Percept, +Action, -Label
                           tree_depth/2,                % +Tree, -Depth
                           tree_leaves/2]).             % +Tree, -Count
:- reexport(tree_search, [rows_tree/3,                  % +Rows, +Options, -Tree
                          rows_utilities/2]).           % +Rows, -Ranking

/** <module> The world model's decision trees: learning, updating, predicting

One decision tree per percept cell J predicts that cell's next label from the percept and
the action, o^J_{t+1} = f_J(o_t, a_t) (paper section 3.1, docs/reconstruction.md#the-learner).
A tree is

    leaf(class(Label))                 predict Label
    leaf(copy(J))                      predict the label of percept cell J (1-based)
    split(Attr, Branches, Other)       Attr is action or cell(J); Branches a list of
                                       Value-Subtree pairs sorted by Value (standard
                                       order); Other is none or the Subtree for every
                                       value not listed (the paper's "other" branch)

and the trees of a model are the facts model_tree(Model, Cell, Tree), owned here (other
modules give a model its trees with set_model_trees/2). A cell whose search failed (no
consistent tree within MaxDepth) or ran out of budget has no fact; its prediction is the
atom `unknown`, as is that of an unseen value with no `other` branch.

Search orders (option search/1): `paper` returns the first consistent tree of depth <=
MaxDepth in the paper's order (BuildTree, tree_search). `shallowest_plain` runs the same
search with depth limits 1..MaxDepth and returns the first tree found at the smallest
limit. `shallowest` (the default extension, ours) is `shallowest_plain` with one change in
how leaves are labelled, the frame rule: a node whose instances all keep the cell's own
label is the leaf copy(Cell) ("nothing changes here"), before the class and lowest-index
rules. Which nodes are leaves is unchanged, so the depth found is the same and the tree
is still a shallowest consistent one; only the labels (and hence the `other` groups and
U) differ. It fixes what made plain shallowest trees transfer imperfectly: a small branch
such as "the move is blocked by water" whose few instances happen to show one label
became a class leaf ("sand") or a coincidental copy of a lower cell, where the law is
"the cell keeps its label". Measured (benchmarks/bench_learner.py, 4 random 5x5 training
layouts, 5 unseen test layouts): at 600 transitions plain 97.3-99.5% of next cells over
five data seeds, frame 100% (every percept exact).

By default (option abstain(true)) `shallowest` also predicts nothing where its data give
no support (docs/reconstruction.md#the-learner): its splits list every value they saw and
have no `other` branch, a leaf whose instances support several readings predicts only
where they agree (tree_search:guarded_leaf/4), and a value a split never saw takes the
branch of the labels that behave alike in the whole model (tree_alike). The trees as
searched are kept (searched_tree/3); model_tree/3 holds them filled.

The learner is seven modules, one concern each:

  - tree (this one): a model's lifecycle, options and statistics, learn_model/2 and
    update_model/5 (which cells to (re)build, and storing what they gave), model_tree/3,
    and a model's predictions;
  - tree_index: instance subsets as bitsets, the per-model index of the experience;
  - tree_search: BuildTree, the search for one cell's tree, and plain sample sets;
  - tree_node: one node of the search: its leaf, candidate splits and their utility;
  - tree_reuse: what a rebuild reuses (memo, open attributes, split states, failure
    records), which is why only the nodes and cache hits, not the trees, depend on it;
  - tree_predict: walking a tree;
  - tree_alike: the branches labels that behave alike give to values a split never saw.
*/

:- dynamic
    model_tree/3,                       % Model, Cell, Tree
    raw_tree/3,                         % Model, Cell, Tree as searched (shallowest)
    model_option/3,                     % Model, Key, Value
    cell_status/3,                      % Model, Cell, failed(MaxDepth) | exhausted(Why)
                                        % | unproven(Why) (a tree, max_depth auto)
                                        % | partial(MaxDepth, Actions) (action_fallback)
    model_stat/2,                       % Model, Dict of the last learn/update
    model_total/3,                      % Model, Key, Count (cumulative)
    generation/2,                       % Model, Generation (model_generation/2)
    tree_count/3,                       % Model, Generation, Trees (model_tree_count/2)
    generation_steps/2,                 % Model, [G-G0-Cells, ...] (changed_cells/3)
    model_law/2.                        % Model, the shared law of search `relative`

%!  model_tree(?Model, ?Cell, ?Tree) is nondet.
%
%   The learned tree of Cell (1-based) of Model; no fact for a cell without a tree.

%!  searched_tree(?Model, ?Cell, ?Tree) is nondet.
%
%   Cell's tree as its search found it: in `shallowest` order with abstain(true), before
%   the alike fill (tree_alike), its guarded leaves marked guard(Leaf, Tests); otherwise
%   model_tree/3. What a rebuild must reproduce (the fill reads the whole model).
searched_tree(Model, Cell, Tree) :-
    (   raw_tree(Model, Cell, Tree)
    ;   model_tree(Model, Cell, Tree),
        \+ raw_tree(Model, Cell, _)
    ).

%!  model_option(?Model, ?Key, ?Value) is nondet.
%
%   The options update_model/5 rebuilds Model with (max_depth, search, node_budget,
%   time_limit, memo_limit): those of the last learn_model/2 or set_model_options/2.

:- det(learn_model/2).
:- det(update_model/5).
:- det(predict_percept/4).
:- det(model_stats/2).
:- det(set_model_trees/2).
:- det(set_model_options/2).

defaults([max_depth(3), search(paper), node_budget(inf), time_limit(inf),
          memo_limit(400000), memo_memory(512), learn_budget(inf), abstain(true),
          action_fallback(false), colour_first(false), searched_laws(false),
          own_first(false)]).

                 /*******************************
                 *          LEARNING            *
                 *******************************/

%!  learn_model(+Model:atom, +Options:list_or_dict) is det.
%
%   (Re)build the tree of every cell of Model from all its stored instances. Options:
%
%     - max_depth(D): at most D tests on a path (default 3, the paper's MaxDepth);
%       `auto`: each cell's smallest depth with a consistent tree (tree_search:learn_cell/7)
%     - search(S): `paper` (default), `shallowest`, `shallowest_plain` (see the module
%       header: `shallowest` adds the frame rule for leaves to `shallowest_plain`) or
%       `relative` (`shallowest` searches for a few cells, their shared law stated for
%       the others where it holds: search_opts/2)
%     - node_budget(N): most nodes a single tree's search may expand (default inf)
%     - time_limit(Sec): most seconds a single tree's search may take (default inf);
%       checked at every node expansion, so a search stops within one node's work of
%       its limit
%     - memo_limit(N): forget the memo once it holds more than N entries (default 400000)
%     - memo_memory(MB): forget the memo once it is estimated to take more than MB
%       megabytes, split states included (default 512; see memo_memory_bound/4)
%     - learn_budget(Sec): most seconds one learn_model/2 or update_model/5 call spends
%       searching trees, all cells together (default inf). Each tree's search gets the
%       time left (and at most time_limit); once it is spent, the cells not yet rebuilt
%       are not searched: in an update they keep their previous tree (retried at the
%       next misprediction), in a full learn they keep none and predict nothing
%     - abstain(Bool): in `shallowest` order, predict nothing where the data gives no
%       support (default true; see the module header); false gives the trees of the
%       frame rule alone, with the paper's `other` semantics
%     - action_fallback(Bool): a cell with no consistent tree within MaxDepth keeps,
%       for each action whose instances have a tree within MaxDepth - 1, that tree
%       under a split on the action at the root, and predicts `unknown` for the other
%       actions only (default false: the cell keeps no tree and predicts `unknown`
%       for every action; tree_search:action_fallback/8). Such a cell is listed as
%       `partial`, with the actions that have no tree; more instances cannot give
%       those one, so a misprediction of theirs rebuilds nothing
%     - own_first(Bool): in `relative` order, every child of a split is the shallowest
%       tree its instances have within the depth left (not the first found within it,
%       in rank order), and of the splits that give it, one on the cell's own label is
%       tried before the agent's attributes (default false; tree_search:
%       own_rank/2)
%
%   Other options (such as shape(H, W)) are ignored. A cell with no consistent tree
%   within MaxDepth, or whose search ran out of budget, keeps no tree; model_stats/2
%   lists both kinds. With max_depth(auto) a cell whose budget ran out keeps a
%   consistent tree (the one found, or a greedy one: tree_search:learn_cell/7), listed
%   as unproven, unless the greedy tree's own budget runs out too.
learn_model(Model, Options) :-
    must_be(atom, Model),
    must_be_options(Options),
    get_time(T0),
    set_model_options(Model, Options),
    model_opts(Model, Opts0),
    search_opts(Model, Opts0, Opts),
    prepare(Model, Opts, Ix, Tag),
    retractall(model_tree(Model, _, _)),
    retractall(raw_tree(Model, _, _)),
    retractall(cell_status(Model, _, _)),
    ix_ncells(Ix, NCells),
    new_counter(St),
    budget_deadline(Opts, T0, Deadline),
    (   Opts0.search == relative,
        relative_sample(Model, NCells, Shape, Wraps, Sample)
    ->  forall(member(Cell, Sample),
               budget_cell_store(Model, Ix, Tag, Cell, Opts, Deadline, St)),
        fill_alike(Model, Opts),
        findall(C-T, ( member(C, Sample), law_source(Model, Opts, C, T) ), Learned),
        findall(C, ( between(1, NCells, C), \+ memberchk(C, Sample) ), Rest),
        Shape = H-W, G is H * W,
        retractall(model_law(Model, _)),
        (   relative_law(Learned, Shape, Wraps, Law, _)
        ->  include(>=(G), Rest, Grid),
            law_cells(Model, Law, Shape, Wraps, Grid, LawPairs)
        ;   LawPairs = []
        ),
        forall(member(Cell, Rest),
               (   memberchk(Cell-T, LawPairs)
               ->  assertz(raw_tree(Model, Cell, T)),
                   assertz(model_tree(Model, Cell, T))
               ;   budget_cell_store(Model, Ix, Tag, Cell, Opts, Deadline, St)
               ))
    ;   forall(between(1, NCells, Cell),
               budget_cell_store(Model, Ix, Tag, Cell, Opts, Deadline, St))
    ),
    fill_alike(Model, Opts),
    bump_generation(Model),
    get_time(T1),
    numlist_or_empty(NCells, Cells),
    record_stats(Model, learn, Cells, St, T1-T0).

%   search `relative`: the trees of a few cells are searched (shallowest, abstaining),
%   the law most of them share relative to the agent and the cell (tree_relative) is
%   stated for every other cell and kept where it holds on every instance; the other
%   cells are searched. Every search is the shallowest one's with one change, the order
%   of a node's candidates (near_rank/4): nearest the agent first, so that among the
%   splits that give a tree within the depth the law tests the cell the action acts on
%   (the cell in front for `forward`), not a farther cell that happens to coincide with
%   it in the data. A model without a view shape has no rank (utility order).
search_opts(Model, Opts0, Opts) :-
    (   Opts0.search == relative
    ->  (   view_shape(Model, H-W, _)
        ->  experience_width(Model, NCells),
            near_rank(H, W, NCells, Rank),
            Opts = Opts0.put(_{search:shallowest, rank:Rank})
        ;   Opts = Opts0.put(search, shallowest)
        )
    ;   Opts = Opts0
    ).

%!  near_rank(+H, +W, +NCells, -Rank) is det.
%
%   Rank is ranked(r(R1, ..., Rn), Groups): the rank of every attribute of a view H x W
%   with NCells cells (the grid, then the attributes) and the action (n = NCells + 1):
%   the action 0, an attribute (of the agent, such as `carrying`) 1, the grid cell at
%   offset (DR, DC) from the agent's cell 2 + DR^2 + DC^2; Groups the attributes of
%   each rank, lowest rank first, each group in index order. Candidates of equal rank
%   keep the utility order.
near_rank(H, W, NCells, ranked(Rank, Groups)) :-
    N is NCells + 1,
    findall(K, ( between(1, N, J), attr_rank(J, H, W, N, K) ), Ks),
    Rank =.. [r|Ks],
    findall(K-J, ( between(1, N, J), arg(J, Rank, K) ), KJs),
    keysort(KJs, Sorted),
    group_pairs_by_key(Sorted, KGroups),
    pairs_values(KGroups, Groups).

attr_rank(J, H, W, N, K) :-
    (   J =:= N -> K = 0
    ;   J > H * W -> K = 1
    ;   R is (J - 1) // W, C is (J - 1) mod W,
        K is 2 + (R - H // 2)^2 + (C - W // 2)^2
    ).

view_shape(Model, H-W, Wraps) :-
    vocabulary:model_vocabulary(Model, V),
    vocabulary:vocab_height(V, H), vocabulary:vocab_width(V, W),
    vocabulary:vocab_wraps(V, Wraps).

%   the sampled cells: the agent's cell, its eight neighbours and every attribute
relative_sample(Model, NCells, H-W, Wraps, Sample) :-
    view_shape(Model, H-W, Wraps),
    H >= 3, W >= 3,
    AR is H // 2, AC is W // 2,
    findall(C, ( between(-1, 1, DR), between(-1, 1, DC),
                 C is (AR + DR) * W + AC + DC + 1 ), Near),
    G is H * W + 1,
    numlist_or_empty_from(G, NCells, Attrs),
    append(Near, Attrs, Sample).

numlist_or_empty_from(L, H, Ns) :-
    (   L > H -> Ns = [] ; numlist(L, H, Ns) ).

learn_cell_store(Model, Ix, Tag, Cell, Opts, NewBit, St) :-
    cell_outcome(Model, Ix, Tag, Cell, Opts, NewBit, St, Outcome),
    ix_count(Ix, Count),
    set_cell_built(Tag, Cell, Count),
    store_outcome(Outcome, Model, Cell, Opts).

%   cell_outcome(+Model, +Ix, +Tag, +Cell, +Opts, +Delta, +St, -Outcome): Cell's search
%   (tree_search:learn_cell/7) and, with action_fallback, where it fails the trees of
%   each action's instances (tree_search:action_fallback/8). A cell already `partial`
%   has no tree within MaxDepth (more instances cannot give it one), so its search is
%   not run again: only the actions with a new instance are searched, its failed ones
%   not at all.
cell_outcome(Model, Ix, Tag, Cell, Opts, Delta, St, Outcome) :-
    (   Opts.action_fallback == true,
        cell_status(Model, Cell, partial(_, Failed)),
        searched_tree(Model, Cell, Old)
    ->  action_fallback(Ix, Tag, Cell, Opts, Delta, St, Failed-Old, Outcome)
    ;   learn_cell(Ix, Tag, Cell, Opts, Delta, St, Outcome0),
        (   Outcome0 == failed, Opts.action_fallback == true
        ->  action_fallback(Ix, Tag, Cell, Opts, Delta, St, []-none, Outcome)
        ;   Outcome = Outcome0
        )
    ).

store_outcome(partial(T, Failed), Model, Cell, Opts) :-
    store_outcome(tree(T), Model, Cell, Opts),
    assertz(cell_status(Model, Cell, partial(Opts.max_depth, Failed))).
store_outcome(tree(T, unproven(Why)), Model, Cell, Opts) :-
    store_outcome(tree(T), Model, Cell, Opts),
    assertz(cell_status(Model, Cell, unproven(Why))).
store_outcome(tree(T), Model, Cell, Opts) :-
    retractall(cell_status(Model, Cell, _)),
    retractall(raw_tree(Model, Cell, _)),
    assertz(model_tree(Model, Cell, T)),
    (   abstaining(Opts) -> assertz(raw_tree(Model, Cell, T)) ; true ).
store_outcome(failed, Model, Cell, Opts) :-
    retractall(raw_tree(Model, Cell, _)),
    retractall(cell_status(Model, Cell, _)),
    assertz(cell_status(Model, Cell, failed(Opts.max_depth))).
store_outcome(exhausted(Why), Model, Cell, _) :-
    retractall(raw_tree(Model, Cell, _)),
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
    ;   model_opts(Model, Opts0),
        search_opts(Model, Opts0, Opts),
        prepare(Model, Opts, Ix, Tag),
        ix_count(Ix, Id),
        NewBit is 1 << Id,
        PT =.. [p|Percept],
        NT =.. [p|Next],
        ix_ncells(Ix, NCells),
        (   Opts0.search == relative
        ->  Judged = searched
        ;   tree_array(Model, NCells, Trees),
            Judged = model(Trees)
        ),
        findall(Cell,
                ( between(1, NCells, Cell),
                  \+ cell_status(Model, Cell, failed(_)),
                  \+ ( cell_status(Model, Cell, partial(_, Failed)),
                       memberchk(Action, Failed) ),
                  \+ ( judged_tree(Judged, Model, Cell, T),
                       tree_prediction(T, PT, Action, V),
                       arg(Cell, NT, V) ) ),
                Wrong),
        budget_deadline(Opts, T0, Deadline),
        (   Opts0.search == relative,
            relative_sample(Model, NCells, Shape, Wraps, Sample)
        ->  relative_update(Model, Ix, Tag, Id, NewBit, Opts, Deadline, St,
                            Shape-Wraps, Sample, Wrong, Rebuilt)
        ;   Rebuilt = Wrong,
            forall(member(Cell, Wrong),
                   rebuild_cell(Model, Ix, Tag, Cell, Id, NewBit, Opts, Deadline, St)),
            (   Rebuilt == []
            ->  true
            ;   model_generation(Model, G0),
                fill_alike(Model, Opts),
                bump_generation(Model),
                (   abstaining(Opts)
                ->  true                    % every tree filled again: no refresh
                ;   refresh_tree_array(Model, G0, Rebuilt),
                    note_generation_step(Model, G0, Rebuilt)
                )
            )
        )
    ),
    get_time(T1),
    record_stats(Model, update, Rebuilt, St, T1-T0).

%   rebuild_cell(+Model, +Ix, +Tag, +Cell, +Id, +NewBit, +Opts, +Deadline, +St): search
%   Cell's tree again within the step's budget (none left, or the step's budget ran out
%   during the search: the old tree stays)
rebuild_cell(Model, Ix, Tag, Cell, Id, NewBit, Opts, Deadline, St) :-
    (   cell_opts(Opts, Deadline, COpts)
    ->  new_since_built(Tag, Cell, Id, NewBit, Delta),
        cell_outcome(Model, Ix, Tag, Cell, COpts, Delta, St, Out),
        (   Out = exhausted(time), COpts.time_limit \== Opts.time_limit
        ->  true                            % the step's budget ran out: keep the old tree
        ;   retractall(model_tree(Model, Cell, _)),
            set_cell_built(Tag, Cell, Id),
            store_outcome(Out, Model, Cell, Opts)
        )
    ;   true                                % no budget left: keep the old tree
    ).

%   relative_update(+Model, +Ix, +Tag, +Id, +NewBit, +Opts, +Deadline, +St,
%                   +Shape-Wraps, +Sample, +Wrong, -Rebuilt)
%
%   An update in search `relative`, the shared laws restated: the sampled cells (the
%   agent's, its neighbours, the attributes) that mispredict are searched again; their
%   trees' subtrees for each action, read relative to the agent and the cell, are the
%   candidate laws of that action (tree_relative:action_laws/4), and a grid cell for
%   which every action has a candidate that holds on every stored instance of it takes
%   them (tree_relative:action_law_cells/6: of several that hold, the one that holds for
%   the most cells). They are stated for the other grid cells that mispredict and for
%   the sampled grid cells just searched; where an action's candidates changed, the
%   cells whose trees are such laws (a split on the action at the root) take the new law
%   of that action where one holds (their other branches stay), and the other cells,
%   the sampled ones included, take the laws where all of them hold, so a cell keeps a
%   tree of its own only where no law fits it (a sampled cell's own search prefers the
%   simplest tree, "keeps its label" under a step where the data cannot tell it from the
%   law); a mispredicting cell no law fits is searched.
%   Rebuilt: every cell whose tree was searched or restated, in cell order. So a model
%   stays a few laws through a run, not one tree per cell (docs/minigrid.md).
relative_update(Model, Ix, Tag, Id, NewBit, Opts, Deadline, St, Shape-Wraps, Sample,
                Wrong, Rebuilt) :-
    partition(in_list(Sample), Wrong, WrongSample, WrongRest),
    forall(member(Cell, WrongSample),
           rebuild_cell(Model, Ix, Tag, Cell, Id, NewBit, Opts, Deadline, St)),
    (   WrongSample == [] -> true ; fill_alike(Model, Opts) ),
    findall(C-T, ( member(C, Sample), law_source(Model, Opts, C, T) ), Learned),
    Shape = H-W, G is H * W,
    action_laws(Learned, Shape, Wraps, Laws),
    (   model_law(Model, Laws0) -> true ; Laws0 = [] ),
    exclude(law_kept(Laws0), Laws, Changed),
    retractall(model_law(Model, _)),
    assertz(model_law(Model, Laws)),
    include(>=(G), WrongRest, WrongGrid),
    (   Changed == []
    ->  include(>=(G), WrongSample, SampleGrid),
        append(SampleGrid, WrongGrid, Whole), Others = []
    ;   findall(C, ( member(C, Sample), C =< G, \+ cell_status(Model, C, failed(_)) ),
                SampleGrid),
        findall(C, ( between(1, G, C), \+ memberchk(C, Sample),
                     \+ memberchk(C, WrongRest), \+ cell_status(Model, C, failed(_)) ),
                Rest),
        partition(law_form(Model), Rest, Others, NotLaws),
        append([SampleGrid, WrongGrid, NotLaws], Whole)
    ),
    action_law_cells(Model, Laws, Shape, Wraps, Whole, WrongPairs),
    (   Others == []
    ->  LawPairs = WrongPairs
    ;   action_law_branches(Model, Changed, Shape, Wraps, Others, Branches),
        findall(C-T, ( member(C-Bs, Branches),
                       raw_tree(Model, C, split(action, Bs0, none)),
                       replace_branches(Bs, Bs0, Bs1),
                       T = split(action, Bs1, none) ),
                Partial),
        append(WrongPairs, Partial, LawPairs)
    ),
    findall(C, ( member(C-T, LawPairs), \+ ( raw_tree(Model, C, T0), T0 == T ) ), Stated),
    forall(member(C, Stated),
           (   memberchk(C-T, LawPairs),
               retractall(model_tree(Model, C, _)),
               store_outcome(tree(T), Model, C, Opts.put(abstain, true)) )),
    exclude(has_pair(LawPairs), WrongRest, Search),
    forall(member(Cell, Search),
           rebuild_cell(Model, Ix, Tag, Cell, Id, NewBit, Opts, Deadline, St)),
    append([WrongSample, Stated, Search], Rebuilt0),
    sort(Rebuilt0, Rebuilt),
    (   Rebuilt == [] -> true ; fill_alike(Model, Opts), bump_generation(Model) ).

%   law_source(+Model, +Opts, ?Cell, -Tree): the tree of a sampled Cell its laws are read
%   from: as the alike fill completed it (the default), or with option searched_laws(true)
%   as searched (its guards as tests). From the filled tree, a branch the fill gave (a
%   prior: UnlockPickup's blue box under `toggle` read as the wall it was walked into
%   like) is stated as a law for the cells it holds for, the sampled cell itself
%   included, whose tree as searched then lists it as if its data had shown it: a later
%   fill, with more evidence, can no longer replace it. From the searched tree, every
%   cell's unseen values are the fill's, each fill's afresh.
law_source(Model, Opts, Cell, T) :-
    (   Opts.searched_laws == true
    ->  searched_tree(Model, Cell, T0),
        unguard(T0, T)
    ;   model_tree(Model, Cell, T)
    ).

%   judged_tree(+Judged, +Model, +Cell, -Tree): the tree an update judges Cell by. In
%   search `relative` its tree as searched (guards as tests): a value its splits never
%   saw but the alike fill predicted right is still new to the cell, and its search must
%   see it; judged by the filled tree, the cell kept a tree that never covered that
%   instance, and a later fill (other trees changed, so other evidence) could take the
%   branch away: a tree inconsistent with stored experience, which no later step
%   rebuilds (a stored triple rebuilds nothing). The other orders judge by the model's
%   tree, as the paper's control does.
judged_tree(searched, Model, Cell, T) :-
    (   raw_tree(Model, Cell, T0) -> unguard(T0, T) ; model_tree(Model, Cell, T) ).
judged_tree(model(Trees), _, Cell, T) :-
    arg(Cell, Trees, T),
    T \== no_tree.

%!  tree_array(+Model, +N, -Trees) is det.
%
%   Arg C of Trees is model_tree/3's tree of cell C
%   (1..N), or `no_tree`, for Model's current generation (model_generation/2), kept in
%   a global variable (tree_array_key/2): reading it copies no tree, where model_tree/3
%   copies the whole tree out of the database at every call (an update's check of
%   every cell and each predict_percept/4 did, a copy of every tree each: 133,000 of
%   the 253,000 copies in a replay of task 10's trial). Made anew (one copy of every
%   tree) when the generation or N changed. A model without a generation has had no
%   trees from this module (only facts asserted by hand, as tests do): its array is
%   made at each call and not kept, since nothing would tell when those facts change.
tree_array(Model, N, Trees) :-
    tree_array_key(Model, Key),
    (   generation(Model, G)
    ->  (   nb_current(Key, ta(G, Trees0)),
            functor(Trees0, _, N)
        ->  Trees = Trees0
        ;   fresh_tree_array(Model, N, Trees1),
            nb_setval(Key, ta(G, Trees1)),
            nb_getval(Key, ta(_, Trees))
        )
    ;   fresh_tree_array(Model, N, Trees)
    ).

fresh_tree_array(Model, N, Trees) :-
    functor(Trees, t, N),
    forall(between(1, N, C),
           ( ( model_tree(Model, C, T) -> true ; T = no_tree ),
             nb_setarg(C, Trees, T) )).


%   refresh_tree_array(+Model, +G0, +Cells): the tree array of generation G0, if kept,
%   made that of Model's current generation: only Cells' trees changed since G0 (an
%   update in an order that fills nothing), so only they are copied in
refresh_tree_array(Model, G0, Cells) :-
    tree_array_key(Model, Key),
    (   nb_current(Key, TA),
        TA = ta(G0, Trees)
    ->  functor(Trees, _, N),
        forall(( member(C, Cells), C =< N ),
               ( ( model_tree(Model, C, T) -> true ; T = no_tree ),
                 nb_setarg(C, Trees, T) )),
        model_generation(Model, G),
        nb_setarg(1, TA, G)
    ;   true
    ).

%!  changed_cells(+Model, +G0, -Cells) is semidet.
%
%   Cells holds every cell whose model_tree/3 tree may differ between Model's
%   generation G0 and its current one (model_generation/2); fails where that is not
%   known. Known across the last steps of updates that rebuilt Cells and filled no
%   other tree (note_generation_step/3), what a compiled form of the trees (plan.pl)
%   needs to make again only those cells. Any other change of the trees (a learn, an
%   update in another order or that fills, trees given, a clear) breaks the chain.
changed_cells(Model, G0, Cells) :-
    model_generation(Model, G),
    (   G == G0
    ->  Cells = []
    ;   generation_steps(Model, Steps),
        steps_cells(Steps, G, G0, Cells0),
        sort(Cells0, Cells)
    ).

steps_cells([G1-G01-Cs|Steps], G, G0, Cells) :-
    G1 == G,
    (   G01 == G0
    ->  Cells = Cs
    ;   append(Cs, Cells1, Cells),
        steps_cells(Steps, G01, G0, Cells1)
    ).

%   note_generation_step(+Model, +G0, +Cells): Model's trees went from generation G0
%   to the current one changing only Cells' trees; the last max_generation_steps/1
%   steps are kept, newest first
note_generation_step(Model, G0, Cells) :-
    model_generation(Model, G),
    (   retract(generation_steps(Model, Steps0)) -> true ; Steps0 = [] ),
    max_generation_steps(Max),
    length(Steps0, Len),
    (   Len >= Max
    ->  Keep is Max - 1,
        length(Steps1, Keep),
        append(Steps1, _, Steps0)
    ;   Steps1 = Steps0
    ),
    assertz(generation_steps(Model, [G-G0-Cells|Steps1])).

max_generation_steps(8).

tree_array_key(Model, Key) :-
    atom_concat(lead1_tree_array_, Model, Key).

in_list(List, X) :- memberchk(X, List).

%   law_form(+Model, +Cell): Cell's tree has the form of stated laws (a split on the
%   action at its root), so a law of one action can replace one branch
law_form(Model, C) :-
    raw_tree(Model, C, split(action, _, none)).

%   law_kept(+Laws0, +A-Laws): action A's candidate laws are those of Laws0
law_kept(Laws0, A-Laws) :-
    memberchk(A-L0, Laws0), L0 =@= Laws.

%   replace_branches(+New, +Old, -Branches): Old's Action-Tree branches with those of
%   New in their place (or added, in standard order)
replace_branches(New, Old, Bs) :-
    foldl(put_branch, New, Old, Bs0),
    keysort(Bs0, Bs).

put_branch(A-T, Bs0, [A-T|Bs1]) :-
    (   selectchk(A-_, Bs0, Bs1) -> true ; Bs1 = Bs0 ).
has_pair(Pairs, K) :- memberchk(K-_, Pairs).

%   budget_deadline(+Opts, +T0, -Deadline): when the learn_budget started at T0 ends
budget_deadline(Opts, T0, Deadline) :-
    B = Opts.learn_budget,
    (   B == inf -> Deadline = inf ; Deadline is T0 + B ).

%   cell_opts(+Opts, +Deadline, -CellOpts) is semidet: Opts for one more tree, its
%   time_limit cut to the budget left; fails when none is left
cell_opts(Opts, inf, Opts) :- !.
cell_opts(Opts, Deadline, COpts) :-
    get_time(Now),
    Left is Deadline - Now,
    Left > 0,
    TL = Opts.time_limit,
    (   TL \== inf, TL =< Left
    ->  COpts = Opts
    ;   COpts = Opts.put(time_limit, Left)
    ).

%   budget_cell_store(+Model, +Ix, +Tag, +Cell, +Opts, +Deadline, +St): learn_cell_store/7
%   within the learn_budget left; none left: the cell is out of time (no tree)
budget_cell_store(Model, Ix, Tag, Cell, Opts, Deadline, St) :-
    cell_memo_bound(Model, Ix, Tag, Opts, St),
    (   cell_opts(Opts, Deadline, COpts)
    ->  learn_cell_store(Model, Ix, Tag, Cell, COpts, 0, St)
    ;   store_outcome(exhausted(time), Model, Cell, Opts)
    ).

%   cell_memo_bound(+Model, +Ix, +Tag, +Opts, +St): the memo's memory bound, checked
%   before each cell of a learn (tree_reuse:memo_memory_bound/5; prepare/4 checks it
%   before the learn), Tag's memo restarted empty if it was forgotten
cell_memo_bound(Model, Ix, Tag, Opts, St) :-
    st_nodes(St, Pending),
    ix_nattrs(Ix, NAttrs),
    ix_count(Ix, Count),
    memo_memory_bound(Model, NAttrs, Count, Opts.memo_memory, Pending),
    ensure_memo_tag(Model, Tag).

%   In `shallowest` order the trees as searched are kept (raw_tree/3) and the model's
%   trees are them with the branches tree_alike gives to values a split never saw,
%   recomputed over every tree whenever a tree changes (the evidence is the whole model's).
%   A tree given whole (set_model_trees/2: a model file read) is its own searched tree
%   (searched_tree/3), so a rebuild after a model file was read keeps the file's other
%   trees rather than only the rebuilt ones.
fill_alike(Model, Opts) :-
    (   abstaining(Opts)
    ->  findall(C-T, searched_tree(Model, C, T), Raw),
        (   Opts.colour_first == true -> Order = colour_first ; Order = alike_first ),
        alike_fill_unguarded(Raw, Order, Filled),
        retractall(model_tree(Model, _, _)),
        forall(member(C-T, Filled), assertz(model_tree(Model, C, T)))
    ;   true
    ).

abstaining(Opts) :-
    Opts.search == shallowest,
    Opts.abstain == true.

%!  set_model_options(+Model:atom, +Options:list_or_dict) is det.
%
%   Make Options (as learn_model/2 takes them; defaults for those not given, others
%   ignored) the options update_model/5 rebuilds Model with, replacing those stored.
%   Raises the errors learn_model/2 would for a bad value.
set_model_options(Model, Options) :-
    must_be(atom, Model),
    must_be_options(Options),
    defaults(Defs),
    findall(K-V,
            ( member(D, Defs),
              functor(D, K, 1), arg(1, D, Def),
              Q =.. [K, V],
              option(Q, Options, Def) ),
            KVs),
    forall(member(K-V, KVs), check_option(K, V)),
    retractall(model_option(Model, _, _)),
    forall(member(K-V, KVs), assertz(model_option(Model, K, V))).

%   Options as option/2,3 read them: a list of Name(Value), or a dict (what the API
%   gets from Python)
must_be_options(Options) :-
    (   is_dict(Options)
    ->  true
    ;   must_be(list, Options)
    ).

check_option(max_depth, V) :- !, ( V == auto -> true ; must_be(nonneg, V) ).
check_option(search, V) :- !, check_search_order(V).
check_option(node_budget, V) :- !, ( V == inf -> true ; must_be(positive_integer, V) ).
check_option(time_limit, V) :- !,
    (   V == inf -> true ; must_be(number, V), ( V > 0 -> true ; domain_error(positive, V) ) ).
check_option(memo_limit, V) :- !, must_be(nonneg, V).
check_option(memo_memory, V) :- !, ( V == inf -> true ; must_be(positive_integer, V) ).
check_option(learn_budget, V) :- !,
    (   V == inf -> true ; must_be(number, V), ( V > 0 -> true ; domain_error(positive, V) ) ).
check_option(abstain, V) :- !, must_be(boolean, V).
check_option(action_fallback, V) :- !, must_be(boolean, V).
check_option(colour_first, V) :- !, must_be(boolean, V).
check_option(searched_laws, V) :- !, must_be(boolean, V).
check_option(own_first, V) :- !, must_be(boolean, V).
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
    (   Opts.search == shallowest, Opts.abstain == true
    ->  atomic_list_concat([Model, '/', Opts.search, '/abstain'], Tag0)
    ;   atomic_list_concat([Model, '/', Opts.search], Tag0)
    ),
    (   get_dict(rank, Opts, _) -> atom_concat(Tag0, '/near', Tag) ; Tag = Tag0 ),
    ensure_memo_tag(Model, Tag),
    set_memo_cap(Tag, Opts.memo_memory),
    memo_housekeeping(Model, Opts.memo_limit),
    ix_nattrs(Ix, NAttrs),
    ix_count(Ix, Count),
    memo_memory_bound(Model, NAttrs, Count, Opts.memo_memory).

%!  clear_model(+Model:atom) is det.
%
%   Forget Model's trees, options, statistics and memo (not its experience).
clear_model(Model) :-
    clear_memo(Model),
    retractall(model_tree(Model, _, _)),
    retractall(raw_tree(Model, _, _)),
    retractall(model_option(Model, _, _)),
    retractall(cell_status(Model, _, _)),
    retractall(model_stat(Model, _)),
    retractall(model_total(Model, _, _)),
    retractall(model_law(Model, _)),
    retractall(tree_count(Model, _, _)),
    retractall(generation_steps(Model, _)),
    tree_array_key(Model, Key),
    (   nb_current(Key, _) -> nb_delete(Key) ; true ),
    bump_generation(Model).

%!  set_model_trees(+Model:atom, +Pairs:list) is det.
%
%   Make the Cell-Tree pairs in Pairs Model's trees, forgetting its old trees, options,
%   statistics and memo (as clear_model/1). The one way other modules (model files,
%   hand-built trees) give a model its trees: model_tree/3 is owned here.
set_model_trees(Model, Pairs) :-
    must_be(list, Pairs),
    clear_model(Model),
    forall(member(Cell-Tree, Pairs), assertz(model_tree(Model, Cell, Tree))),
    bump_generation(Model).

%!  model_generation(+Model:atom, -Generation:integer) is det.
%
%   A number that changes whenever Model's trees may have changed (a learn, an update
%   that rebuilt trees, new trees given, a clear), unique across models: what a
%   compiled form of the trees (plan.pl) checks instead of hashing every tree.
model_generation(Model, G) :-
    (   generation(Model, G0) -> G = G0 ; G = 0 ).

bump_generation(Model) :-
    flag(tree_generation, G0, G0 + 1),
    G is G0 + 1,
    retractall(generation(Model, _)),
    assertz(generation(Model, G)).

                 /*******************************
                 *          STATISTICS          *
                 *******************************/

record_stats(Model, Op, Cells, St, Secs0) :-
    st_nodes(St, Nodes),
    st_hits(St, Hits),
    Secs is Secs0,
    findall(C, cell_status(Model, C, failed(_)), Failed),
    findall(C-W, cell_status(Model, C, exhausted(W)), Exh),
    findall(C, cell_status(Model, C, unproven(_)), Unproven),
    findall(C, cell_status(Model, C, partial(_, _)), Partial),
    model_tree_count(Model, Trees),
    experience_width(Model, NCells),
    transition_count(Model, Count),
    add_total(Model, nodes, Nodes, TN),
    add_total(Model, cache_hits, Hits, TH),
    add_memo_entries(Model, Nodes, ME),
    pairs_keys(Exh, ExhCells),
    Dict = _{op:Op, cells:NCells, instances:Count, trees:Trees, nodes:Nodes,
             cache_hits:Hits, failed:Failed, exhausted:ExhCells, unproven:Unproven,
             partial:Partial,
             rebuilt:Cells,
             seconds:Secs, total_nodes:TN, total_cache_hits:TH, memo_entries:ME},
    retractall(model_stat(Model, _)),
    assertz(model_stat(Model, Dict)).

%   model_tree_count(+Model, -Trees): the number of Model's model_tree/3 facts, counted
%   once per model generation (model_generation/2 changes with every change of its
%   trees). Counting them calls model_tree/3, which copies each tree out of the
%   database, and an update that rebuilds nothing leaves them as they were: counted at
%   every update, 70,000 tree copies in task 10's trial, four in five of them at
%   updates that rebuilt nothing in task 8's. A model without a generation (facts
%   asserted by hand) is counted at each call.
model_tree_count(Model, Trees) :-
    (   generation(Model, G)
    ->  (   tree_count(Model, G, Trees0)
        ->  Trees = Trees0
        ;   aggregate_all(count, model_tree(Model, _, _), Trees),
            retractall(tree_count(Model, _, _)),
            assertz(tree_count(Model, G, Trees))
        )
    ;   aggregate_all(count, model_tree(Model, _, _), Trees)
    ).

add_total(Model, Key, N, Total) :-
    (   retract(model_total(Model, Key, T0)) -> true ; T0 = 0 ),
    Total is T0 + N,
    assertz(model_total(Model, Key, Total)).

%!  model_stats(+Model:atom, -Stats:dict) is det.
%
%   What the last learn_model/2 or update_model/5 did: `op` (learn or update), `cells`,
%   `instances`, `trees` (cells with a tree), `nodes` (nodes expanded), `cache_hits`,
%   `failed` (cells with no consistent tree within MaxDepth), `exhausted` (cells whose
%   search ran out of node or time budget), `unproven` (cells whose tree, with max_depth
%   `auto`, was kept when the budget ran out before its depth was proved the smallest),
%   `rebuilt` (cells (re)built), `seconds`, and
%   the cumulative `total_nodes`, `total_cache_hits`, `memo_entries`.
model_stats(Model, Stats) :-
    (   model_stat(Model, S0)
    ->  Stats = S0
    ;   experience_width(Model, NCells),
        transition_count(Model, Count),
        Stats = _{op:none, cells:NCells, instances:Count, trees:0, nodes:0,
                  cache_hits:0, failed:[], exhausted:[], unproven:[], rebuilt:[],
                  seconds:0,
                  total_nodes:0, total_cache_hits:0, memo_entries:0}
    ).

                 /*******************************
                 *          PREDICTION          *
                 *******************************/

%   a model's trees applied (tree_predict walks one tree)

%!  predict_percept(+Model:atom, +Percept:list, +Action:atom, -Next:list) is det.
%
%   The whole predicted next percept: for every cell its tree's label, or the atom
%   `unknown` where the cell has no tree or its tree meets a value it has no branch for.
predict_percept(Model, Percept, Action, Next) :-
    PT =.. [p|Percept],
    functor(PT, _, N),
    tree_array(Model, N, Trees),
    predict_cells(Percept, 1, Trees, PT, Action, Next).

predict_cells([], _, _, _, _, []).
predict_cells([_|T], C, Trees, PT, A, [V|Vs]) :-
    arg(C, Trees, Tree),
    (   Tree == no_tree
    ->  V = unknown
    ;   tree_prediction(Tree, PT, A, V)
    ),
    C1 is C + 1,
    predict_cells(T, C1, Trees, PT, A, Vs).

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
