:- module(lead1_api,
          [ search_orders/1,            % -Orders
            raise_stack_limit/2,        % +Bytes, -Limit
            new_model/8,                % +M, +H, +W, +Actions, +Labels, +Attributes, +Wraps, +Options
            set_model_options/2,        % +M, +Options
            add_transition/6,           % +M, +P, +A, +N, -New, -Old
            add_transitions/4,          % +M, +Percepts, +Triples, -Added
            experience_triples/2,       % +M, -Triples
            experience_slice/5,         % +M, +From, +To, -Percepts, -Triples
            learn/2,                    % +M, +Options
            update/6,                   % +M, +P, +A, +N, -Rebuilt, -Old
            predict/4,                  % +M, +P, +A, -N
            predict_actions/4,          % +M, +P, +As, -Ns
            model_trees/2,              % +M, -Trees
            action_laws/3,              % +M, +Action, -Laws
            set_trees/3,                % +M, +Trees, +Options
            resize_model/4,             % +M, +H, +W, -Result
            model_stats/4,              % +M, -Transitions, -Cells, -Stats
            save_model/2,               % +M, +File
            save_model/3,               % +M, +File, -Result
            load_model/4,               % +M, +File, +Options, -Result
            goal_vocabulary/7,          % +M, +H, +W, +Actions, +Labels, +Attributes, +Wraps
            goal_shape/3,               % +M, +H, +W
            goal_options/2,             % +M, +Options
            goal_add/4,                 % +M, +P, +R, -New
            goal_observe/5,             % +M, +P, +R, -New, -Induced
            goal_induce/2,              % +M, -Found
            goal_holds/2,               % +M, +P
            goal_rule/2,                % +M, -Text
            goal_reads_attribute/3,     % +M, +Name, -Reads
            goal_mission_reference/3,   % +M, +P, -Place
            goal_counts/3,              % +M, -Positives, -Negatives
            goal_clear/1,               % +M
            goal_seed_negatives/2,      % +From, +To
            plan/4,                     % +M, +P, +Options, -Result
            egomap_place/9,             % +S, +Map, +Pred, +View, +Carry, +Turn, +Solid, -Result, -How
            egomap_window/2             % +S, -Window
          ]).
:- use_module(library(error)).
:- use_module(library(apply)).
:- use_module(library(aggregate)).
:- use_module(vocabulary, [make_vocab/2, set_model_vocabulary/2, model_vocabulary/2,
                              vocab_height/2, vocab_width/2, vocab_actions/2,
                              vocab_labels/2, vocab_attributes/2, vocab_wraps/2,
                              set_model_shape/3]).
:- use_module(experience, []).
:- use_module(learner/tree, []).
:- use_module(learner/tree_index, []).
:- use_module(learner/tree_relative, []).
:- use_module(learner/tree_search, []).
:- use_module(learner/tree_laws, []).
:- use_module(rules, []).
:- use_module(goal, []).
:- use_module(plan, []).
:- use_module(egomap, []).

/** <module> The Prolog API of LEAD1: the only predicates Python calls

Python (lead1/model/world_model.py, lead1/model/goal_test.py, lead1/model/planner.py, through lead1/model/bridge.py)
calls these predicates and nothing else, one call per operation, with constant query
strings; data crosses as janus converts it: atoms for Python strings, lists, integers,
floats, `true`/`false` for booleans, dicts for results. Loading this module loads every
module of the project.

A model M is named by an atom. Its vocabulary (vocabulary.pl) is the shape H x W of its
view, its Actions (in the environment's order), its Labels, its Attributes (the percept's
values after the grid: cells H*W+1, ...) and Wraps (whether the view wraps around its
edges). Percepts are lists of H*W + |Attributes| atoms. Options are `[[Name, Value], ...]`
one dict of learner options (tree:learn_model/2: max_depth, search, node_budget,
time_limit, learn_budget, action_fallback, colour_first,
searched_laws, own_first), read with option/2,3; an option left out
takes the learner's default (no limit, for the budgets). Booleans cross as janus gives them: `@(true)` and
`@(false)` (Python's True and False), both ways.
*/

%   The global stack grows only when a garbage collection would free less than half of
%   it (SWI-Prolog's default, factor 3, grows it already below two thirds). The
%   learner's index lives on the global stack (tree_index), and a big index kept the
%   stack at three times its size: learning grieco_mapk's 80,000 transitions peaked at
%   2.7 GB with the default and 1.1 GB with this, in the same CPU time
%   (benchmarks/README.md, Boolean networks). It changes when memory is collected,
%   never what is computed.
:- set_prolog_stack(global, factor(2)).

%!  raise_stack_limit(+Bytes:integer, -Limit:integer) is det.
%
%   Let this thread's stacks grow to Bytes if their limit is lower (SWI-Prolog's default
%   is 1 GB); Limit is the limit now. A big view's learner index lives on the global
%   stack (tree_index: BabyAI-OpenDoor's 43 x 43 view, a few hundred steps, took most of
%   1 GB), and a search or update on top of it then stopped the run with `Stack limit
%   (1.0Gb) exceeded`. The stacks still grow only as far as they are used.
raise_stack_limit(Bytes, Limit) :-
    must_be(positive_integer, Bytes),
    current_prolog_flag(stack_limit, L0),
    (   Bytes > L0 -> set_prolog_flag(stack_limit, Bytes) ; true ),
    current_prolog_flag(stack_limit, Limit).

:- det(search_orders/1).
:- det(raise_stack_limit/2).
:- det(new_model/8).
:- det(set_model_options/2).
:- det(add_transition/6).
:- det(add_transitions/4).
:- det(experience_triples/2).
:- det(experience_slice/5).
:- det(learn/2).
:- det(update/6).
:- det(predict/4).
:- det(predict_actions/4).
:- det(model_trees/2).
:- det(action_laws/3).
:- det(set_trees/3).
:- det(resize_model/4).
:- det(model_stats/4).
:- det(save_model/2).
:- det(save_model/3).
:- det(load_model/4).
:- det(goal_vocabulary/7).
:- det(goal_shape/3).
:- det(goal_options/2).
:- det(goal_add/4).
:- det(goal_observe/5).
:- det(goal_induce/2).
:- det(goal_rule/2).
:- det(goal_reads_attribute/3).
:- det(goal_counts/3).
:- det(goal_clear/1).
:- det(goal_seed_negatives/2).
:- det(plan/4).
:- det(egomap_place/9).
:- det(egomap_window/2).

                 /*******************************
                 *          THE MODEL           *
                 *******************************/

%!  search_orders(-Orders:list(atom)) is det.
%
%   The learner's search orders (tree_search:search_orders/1), the one list; Python's
%   is tested against it.
search_orders(Orders) :-
    tree_search:search_orders(Orders).

%   janus's booleans (@(true), @(false)) and the learner's (true, false)
py_bool(@(true), true).
py_bool(@(false), false).

%!  new_model(+M, +H, +W, +Actions, +Labels, +Attributes, +Wraps, +Options) is det.
%
%   Start model M afresh: no experience, no trees; its vocabulary and learner options
%   as given.
new_model(M, H, W, Actions, Labels, Attributes, PyWraps, Options) :-
    must_be(atom, M),
    py_bool(PyWraps, Wraps),
    make_vocab([height(H), width(W), actions(Actions), labels(Labels),
                attributes(Attributes), wraps(Wraps)], V),
    tree_index:forget_index(M),         % first: the index may fill most of the global
    experience:clear_experience(M),     % stack (a big view's), which the clear needs
    rules:clear_model_trees(M),
    set_model_vocabulary(M, V),
    set_model_options(M, Options).

%!  set_model_options(+M, +Options:dict) is det.
%
%   Make Options the learner options update/6 rebuilds M's trees with, replacing the
%   old ones (validated as tree:learn_model/2 validates them).
set_model_options(M, Options) :-
    must_be(dict, Options),
    learner_options(Options, Opts),
    tree:set_model_options(M, Opts).

%   learner_options(+Options, -Opts): Options with janus's booleans as the learner's
%   (action_fallback, colour_first, searched_laws, own_first)
learner_options(Options, Opts) :-
    dict_pairs(Options, Tag, Pairs0),
    maplist(learner_option, Pairs0, Pairs),
    dict_pairs(Opts, Tag, Pairs).

learner_option(K-V0, K-V) :-
    (   py_bool(V0, V1) -> V = V1 ; V = V0 ).

%!  add_transition(+M, +P, +A, +N, -New, -Old) is det.
%
%   Store the transition; New is `true` (new), `false` (already stored) or
%   `contradiction`: the same percept and action were stored with the next percept Old
%   ([] otherwise).
add_transition(M, P, A, N, New, Old) :-
    catch(( experience:add_transition(M, P, A, N, New), Old = [] ),
          error(lead1_contradiction(_, _, Old, _), _),
          New = contradiction).

%!  add_transitions(+M, +Percepts, +Triples, -Added) is det.
%
%   Store `[[I, A, J], ...]`, I and J the 0-based positions of the triple's percept and
%   next percept in Percepts (each distinct percept given once); Added is how many were
%   new.
add_transitions(M, Percepts, Triples, Added) :-
    experience:add_shared_transitions(M, Percepts, Triples, Added).

%!  experience_triples(+M, -Triples) is det.
%
%   Every stored transition of M as `[P, A, N]`, in order of arrival.
experience_triples(M, Triples) :-
    experience:experience_triples(M, Triples).

%!  experience_slice(+M, +From, +To, -Percepts, -Triples) is det.
%
%   The stored transitions of M with ids From..To (1-based, in order of arrival), in
%   add_transitions/4's form (each distinct percept once, triples of positions): a big
%   store read a slice at a time.
experience_slice(M, From, To, Percepts, Triples) :-
    experience:experience_shared_slice(M, From, To, Percepts, Triples).

%!  learn(+M, +Options:dict) is det.
%
%   Build every cell's tree of M from its experience, with the learner Options.
learn(M, Options) :-
    must_be(dict, Options),
    learner_options(Options, Opts),
    tree:learn_model(M, Opts).

%!  update(+M, +P, +A, +N, -Rebuilt, -Old) is det.
%
%   Store the transition and rebuild the trees that mispredict it; Rebuilt are their
%   cells and Old is []. A contradiction is data, as in add_transition/6: the same
%   percept and action were stored with the next percept Old, Rebuilt is the atom
%   `contradiction`, and nothing changed.
update(M, P, A, N, Rebuilt, Old) :-
    catch(( tree:update_model(M, P, A, N, Rebuilt), Old = [] ),
          error(lead1_contradiction(_, _, Old, _), _),
          Rebuilt = contradiction).

%!  predict(+M, +P, +A, -N) is det.
%
%   The next percept after A in P: a label per cell, `unknown` where M has no prediction.
predict(M, P, A, N) :-
    tree:predict_percept(M, P, A, N).

%!  predict_actions(+M, +P, +As, -Ns) is det.
%
%   predict/4 for each action of As in P, in one call: Ns the next percepts, in order.
predict_actions(M, P, As, Ns) :-
    maplist(predict(M, P), As, Ns).

%!  resize_model(+M, +H, +W, -Result) is det.
%
%   Make M a model of H x W views: the law most of its cells share, relative to the
%   agent and the cell, stated for every cell of the new view, the cells near the agent
%   that follow other laws and the attributes keeping theirs (tree_relative:
%   transfer_trees/6); the vocabulary's shape becomes H x W, the rest stays. Result is
%   `ok`, or the reason (a string) M's laws do not carry (they are not relative); then
%   M is unchanged.
resize_model(M, H, W, Result) :-
    must_be(positive_integer, H),
    must_be(positive_integer, W),
    model_vocabulary(M, V),
    vocab_height(V, H0), vocab_width(V, W0), vocab_wraps(V, Wraps),
    vocab_attributes(V, Ats),
    length(Ats, NAttrs),
    findall(C-T, tree:model_tree(M, C, T), Pairs),
    catch(tree_relative:transfer_trees(Pairs, H0-W0, Wraps, NAttrs, H-W, New),
          error(domain_error(relative_model, Why), _),
          true),
    (   var(Why)
    ->  tree:set_model_trees(M, New),
        set_model_shape(M, H, W),
        Result = ok
    ;   format(string(Result), 'its laws are not relative: ~w', [Why])
    ).

%!  model_trees(+M, -Trees) is det.
%
%   M's trees in the nested-list form of rules:model_tree_list/2.
model_trees(M, Trees) :-
    rules:model_tree_list(M, Trees).

%!  action_laws(+M, +Action, -Laws) is det.
%
%   Every cell's tree of M restricted to Action and read relative to the agent and the
%   cell (tree_laws:action_laws/3): what `lead1 rules show` and `rules diff` word.
action_laws(M, Action, Laws) :-
    tree_laws:action_laws(M, Action, Laws).

%!  set_trees(+M, +Trees, +Options) is det.
%
%   Make Trees (the form model_trees/2 gives) M's trees, with learner Options.
set_trees(M, Trees, Options) :-
    rules:put_model_tree_list(M, Trees),
    set_model_options(M, Options).

%!  model_stats(+M, -Transitions:integer, -Cells:list, -Stats:dict) is det.
%
%   How many transitions M has stored, the cells that have a tree, and what the last
%   learn or update did (tree:model_stats/2; an empty dict before any experience).
model_stats(M, Transitions, Cells, Stats) :-
    experience:transition_count(M, Transitions),
    aggregate_all(bag(C), tree:model_tree(M, C, _), Cells),
    (   Transitions > 0
    ->  tree:model_stats(M, Stats)
    ;   Stats = _{}
    ).

%!  save_model(+M, +File) is det.
%!  save_model(+M, +File, -Result) is det.
%
%   Write M as a model file (rules:save_model/2). Result is `ok`, or the system's reason
%   (an atom) when File cannot be written.
save_model(M, File) :-
    rules:save_model(M, File).
save_model(M, File, Result) :-
    catch(( rules:save_model(M, File), Result = ok ),
          error(lead1_output(_, Reason), _),
          Result = Reason).

%!  load_model(+M, +File, +Options, -Result:dict) is det.
%
%   Read the model file File into M (rules:load_model/2) and set its learner Options.
%   Result is `_{ok: @(true), h:H, w:W, actions:As, labels:Ls, attributes:Ats, wraps:B}`, or
%   `_{ok: @(false), line:Line, message:Msg}` for a damaged file (M unchanged).
load_model(M, File, Options, Result) :-
    catch(( rules:load_model(M, File),
            set_model_options(M, Options),
            model_vocabulary(M, V),
            vocab_dict(V, Result)
          ),
          error(lead1_model_file(_, Line, Msg), _),
          Result = _{ok: @(false), line:Line, message:Msg}).

vocab_dict(V, _{ok: @(true), h:H, w:W, actions:As, labels:Ls, attributes:Ats, wraps:PyB}) :-
    vocab_height(V, H), vocab_width(V, W),
    vocab_actions(V, As), vocab_labels(V, Ls),
    vocab_attributes(V, Ats), vocab_wraps(V, B),
    py_bool(PyB, B).

                 /*******************************
                 *        THE GOAL TEST         *
                 *******************************/

%!  goal_vocabulary(+M, +H, +W, +Actions, +Labels, +Attributes, +Wraps) is det.
%
%   Give M this vocabulary (the goal test and the world model of M share it).
goal_vocabulary(M, H, W, Actions, Labels, Attributes, PyWraps) :-
    py_bool(PyWraps, Wraps),
    make_vocab([height(H), width(W), actions(Actions), labels(Labels),
                attributes(Attributes), wraps(Wraps)], V),
    set_model_vocabulary(M, V).

%!  goal_shape(+M, +H, +W) is det.
%
%   Give M an H x W view, keeping the rest of its vocabulary (the paper's if it has none).
goal_shape(M, H, W) :-
    goal:goal_shape(M, H, W).

%!  goal_options(+M, +Options:dict) is det.
%
%   How M's goal test is induced from now on. Keys: `bounds`, `first` (the default),
%   `widest` or `narrowest` (goal:set_goal_bounds/2); `twins`, a boolean (default
%   false): whether the percepts stored from now on have twin features
%   (goal:set_goal_twins/2).
goal_options(M, Options) :-
    must_be(dict, Options),
    (   get_dict(bounds, Options, Bounds) -> true ; Bounds = first ),
    goal:set_goal_bounds(M, Bounds),
    (   get_dict(twins, Options, PyTwins) -> py_bool(PyTwins, Twins) ; Twins = false ),
    goal:set_goal_twins(M, Twins).

%!  goal_add(+M, +P, +R, -New) is det.
%!  goal_observe(+M, +P, +R, -New, -Induced) is det.
%!  goal_induce(+M, -Found) is det.
%!  goal_holds(+M, +P) is semidet.
%!  goal_counts(+M, -Positives, -Negatives) is det.
%!  goal_clear(+M) is det.
%
%   goal:add_goal_pair/4, goal:observe_goal_pair/5, goal:induce_goal/2,
%   goal:goal_holds/2, goal:goal_pair_count/3 and goal:clear_goal/1.
goal_add(M, P, R, PyNew) :-
    goal:add_goal_pair(M, P, R, New),
    py_bool(PyNew, New).
goal_observe(M, P, R, PyNew, PyInduced) :-
    goal:observe_goal_pair(M, P, R, New, Induced),
    py_bool(PyNew, New),
    py_bool(PyInduced, Induced).
goal_induce(M, PyFound) :-
    goal:induce_goal(M, Found),
    py_bool(PyFound, Found).
goal_holds(M, P) :-
    goal:goal_holds(M, P).
goal_counts(M, P, N) :-
    goal:goal_pair_count(M, P, N).
goal_clear(M) :-
    goal:clear_goal(M).

%!  goal_seed_negatives(+From, +To) is det.
%
%   To's stored pairs become From's percepts, every one with reward 0 (To's rule is
%   gone). The agent's failure test starts so at the first failure: every percept met
%   before was no failure, and the paper's worlds, which have none, never pay for a
%   second store.
goal_seed_negatives(From, To) :-
    goal:goal_pairs(From, Pairs),
    maplist([pair(H, W, _, P), pair(H, W, 0, P)]>>true, Pairs, Negatives),
    goal:set_goal_pairs(To, Negatives).

%!  goal_rule(+M, -Text) is det.
%
%   M's goal test as Prolog text (goal:goal_rule/2), or `@(none)` (Python's None) when M
%   has none.
goal_rule(M, Text) :-
    (   goal:goal_rule(M, Text0)
    ->  Text = Text0
    ;   Text = @(none)
    ).

%!  goal_reads_attribute(+M, +Name, -Reads:boolean) is det.
%
%   Reads is `true` iff some term of M's goal test reads attribute Name (`attr(Name, V)`
%   or `no_attr(Name, V)`): a goal that is, e.g., an action taken (`attr(last_action,
%   done)`).
goal_reads_attribute(M, Name, PyReads) :-
    goal:goal_rule_terms(M, Terms),
    (   Terms \== none, member(Term, Terms),
        ( memberchk(attr(Name, _), Term) ; memberchk(no_attr(Name, _), Term) )
    ->  Reads = true
    ;   Reads = false
    ),
    py_bool(PyReads, Reads).

%!  goal_mission_reference(+M, +P, -Place) is det.
%
%   goal:mission_reference/3 for Python: Place is the string `carried`, the number of
%   grid cells holding the object, or `@(none)` (None) where M's percept names none.
goal_mission_reference(M, P, Place) :-
    goal:mission_reference(M, P, Place0),
    (   Place0 = cells(N) -> Place = N
    ;   Place0 == carried -> Place = "carried"
    ;   Place = @(none)
    ).

                 /*******************************
                 *         THE PLANNER          *
                 *******************************/

%!  plan(+M, +P, +Options:dict, -Result:dict) is det.
%
%   plan:plan/5 from percept P over M's actions, the one planner entry point. Options
%   (a dict, janus passes Python's; every key but `goal` optional):
%
%     - goal: `percept` (equality with the percept `goal_percept`), `learned` (M's
%       induced goal test), `novel`, `unpredicted` (the exploration extension: to the
%       nearest percept never been in or not fully predicted, or not fully predicted
%       only) or `local` (the nearest action never taken in the neighbourhood of the
%       cells `cells`, `seen` the [Action|Values] lists taken; plan.pl), with
%       `frontier` [Unseen, Opaque, Window, Min] also to the map's frontier (plan.pl's
%       local/3: Window the 7 x 7 view's cells in an egocentric map, egomap_window/2;
%       a state counts whose next view shows at least Min cells never seen); with
%       `relate` (a list, the ring: cells among `cells`) the mission's slots are read as
%       which of the mission's objects each other cell holds, the ring's cells as the
%       objects they hold together (plan.pl, goal:mission_key/3)
%     - depth: depth limit (default 15); node_cap: most nodes expanded (an integer,
%       default 20000) or `auto` with node_per_depth K: at most K x (D + 1) nodes by
%       the end of depth D (plan.pl)
%     - fail: the goal-test store of a failure test (`none`: no failure test)
%     - unknown: `prune` (default) or `keep`, the planner's option unknown/1
%     - heuristic: `none` (default: breadth-first) or `distance` (with a learned goal
%       test: best-first on plan length plus a lower bound read from the goal test;
%       plan.pl)
%     - states: `whole` (default: a state is the whole percept) or `view` (a pose over
%       the start percept and the cells that differ, where the view allows it;
%       plan.pl, plan_view.pl)
%     - merge_movable: `none` (default), `on_cap` or `always`, with goal `local`: states
%       differing only where a put-down object lies beyond the neighbourhood (or a
%       door opened or closed there, or in an attribute nothing reads) are one,
%       always or in a second search where the cap stopped the first (plan.pl)
%     - merge_unread: true or false (default), with the learned goal test: states
%       differing only in attributes nothing reads are one, an exact merge (plan.pl)
plan(M, P, Options, Result) :-
    get_dict(goal, Options, G0),
    plan_goal(G0, Options, Goal),
    findall(O, plan_option(Options, O), Opts),
    plan:plan(M, P, Goal, Opts, Result).

plan_goal(percept, O, percept(G)) :- !, get_dict(goal_percept, O, G).
plan_goal(local, O, Goal) :- !,
    get_dict(cells, O, Cells0), get_dict(seen, O, Seen),
    (   get_dict(relate, O, Ring), is_list(Ring)
    ->  Cells = related(Cells0, Ring)
    ;   Cells = Cells0
    ),
    (   get_dict(frontier, O, [Unseen, Opaque, Window, Min])
    ->  Goal = local(Cells, Seen, frontier(Unseen, Opaque, Window, Min))
    ;   Goal = local(Cells, Seen)
    ).
plan_goal(G, _, G).

plan_option(O, depth(D)) :- get_dict(depth, O, D).
plan_option(O, Cap) :-
    get_dict(node_cap, O, C),
    (   C == auto -> get_dict(node_per_depth, O, K), Cap = node_cap(auto(K))
    ;   Cap = node_cap(C)
    ).
plan_option(O, unknown(U)) :- get_dict(unknown, O, U).
plan_option(O, fail(F)) :- get_dict(fail, O, F), F \== none.
plan_option(O, heuristic(H)) :- get_dict(heuristic, O, H).
plan_option(O, states(S)) :- get_dict(states, O, S).
plan_option(O, merge_movable(B)) :- get_dict(merge_movable, O, B).
plan_option(O, merge_unread(B)) :-
    get_dict(merge_unread, O, B0),
    (   py_bool(B0, B1) -> B = B1 ; B = B0 ).


                 /*******************************
                 *      THE EGOCENTRIC MAP      *
                 *******************************/

%!  egomap_place(+S, +Map, +Pred, +View, +Carry, +Turn, +Solid, -Result:dict, -How) is det.
%
%   Place a 7 x 7 partial view in the agent's S x S egocentric map (egomap.pl): the
%   motion decided by the model's anticipated map Pred (or [] for none), else by the view
%   and the observed turn, never a step into a cell of the Solid labels; Result
%   `_{map, target, motion}`, How how it was decided.
egomap_place(S, Map, Pred, View, Carry, Turn, Solid, Result, How) :-
    egomap:egomap_place(S, Map, Pred, View, Carry, Turn, Solid, Result, How).

%!  egomap_window(+S, -Window:list) is det.
%
%   The 49 cells of the 7 x 7 view in an S x S map, as 1-based map indices (0 beyond
%   the map; egomap.pl): what the planner's frontier reads (plan/4's option `frontier`).
egomap_window(S, Window) :-
    egomap:egomap_window(S, Window).
