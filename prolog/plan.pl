/*  LEAD1 planner: breadth-first search over a world model's predictions.
*/
:- module(plan,
          [ plan/5,                     % +Model, +Start, +Goal, +Options, -Result
            compiled_predict/4,         % +Model, +Percept, +Action, -Next
            view_path/4                 % +Model, +Percept, +Actions, -Percepts
          ]).
:- use_module(library(lists)).
:- use_module(library(option)).
:- use_module(library(apply)).
:- use_module(library(error)).
:- use_module(library(pairs)).
:- use_module(library(assoc)).
:- use_module(library(aggregate)).
:- use_module(library(ordsets)).
:- use_module(vocabulary).
:- use_module(learner/tree).
:- use_module(learner/tree_predict, [tree_prediction/4]).
:- use_module(goal).
:- use_module(experience, [experience_state/3, experience_instance/5]).
:- use_module(plan_view).

/** <module> Breadth-first planning over predicted percepts

The planner of LEAD1 (paper section 3.3): a breadth-first, depth-limited search in the
space of the agent's percepts, from the current percept, whose successors are the world
model's predictions, returning a shortest action sequence to a percept that passes the
goal test. The whole plan comes back in one call.

A wrong model invents a new percept at almost every step, so pruning duplicate percepts
does not bound the search: the number of expanded nodes is capped as well.

Unknown cells: a predicted percept may hold the atom `unknown` where a tree gives no
prediction. Such a percept is a dead end of the search (option `unknown(prune)`, the
default): it is neither expanded nor a goal, since an unknown cell equals no label and
plans through it are guesses; the agent acts, observes and learns instead. With a
partial model, unknown cells also multiply along a path (copy leaves pass them on), so
expanding them mostly fills the search with invented percepts. `unknown(keep)` expands
them all the same (their known cells still carry information). A prediction that equals
its parent percept (a move the model says is blocked) is not a new node.

Speed: a search may predict thousands of whole percepts from the same trees, and fetching
a tree term from the database copies it at every call. So the model's trees are
compiled, once per distinct set of trees, into a clause per action that computes the
whole next percept (compiled_predict/4): each tree becomes nested if-then-else goals on
arg/3 of the percept. It predicts exactly what tree:predict_percept/4 does. Most
searches of a learning agent predict a few dozen percepts from trees just changed, for
which compiling costs more than it saves: they walk the trees, read once (whole_step/3),
and compile them only when the searches of those trees have made a few hundred
predictions. The trees
and the next percept's cells are read by arg/3 while compiling, so compiling N cells costs
N (a list of N cell-tree pairs walked for every cell made FourRooms' 37 x 37 view, 1,370
cells, cost 0.45 s of CPU per compile, one per plan while the trees change every step).

Option states(view) (plan_view.pl): a state is a pose over the start percept and the
cells that differ from what the pose shows, not the whole percept.
*/

:- meta_predicate plan(+, +, +, :, -).

%!  plan(+Model, +Start:list, +Goal, +Options, -Result:dict) is det.
%
%   Search a shortest action sequence from percept Start to a percept satisfying Goal:
%
%     - percept(GoalPercept): equality with an injected goal percept;
%     - learned: goal:goal_holds(Model, Percept), the induced goal test;
%     - novel: a predicted percept the agent has never been in (no pair of it in the
%       goal test's store, goal:seen_percept/2) or holding `unknown` cells (the model
%       cannot say what the last action does there): the exploration extension, a plan
%       to the nearest experience the agent lacks.
%     - unpredicted: a predicted percept holding `unknown` cells only (the model cannot
%       say what the last action does there): the same extension without the "never
%       been in" part, which in a world drawn anew every episode holds for every
%       percept (every plan would be one step long). Its target is judged by the
%       failure test with its unknown cells read as before the step too
%       (failing_known/3): what that test reads there may be unknown.
%     - local(Cells, Tried, Frontier): as local(Cells, Tried), and with Frontier =
%       frontier(Unseen, Opaque, Window, Min) (an egocentric map's: Window its view's
%       49 cells as map indices) also the nearest state whose next view would show at
%       least Min cells never seen (Unseen), the most of them at that depth: the
%       map's frontier (see note_frontier/3); Frontier `none` is local/2
%     - local(Cells, Tried): the nearest action A, in a percept P reached by the plan,
%       such that [A|K] is none of the lists Tried, K being P's values at the cells
%       Cells (indices: e.g. the agent's cell, the one ahead and the attributes), or
%       whose predicted outcome holds `unknown` cells. The plan ends with A, whatever
%       the model predicts it does (blocked included): the agent has never taken that
%       action in that neighbourhood (toggle, facing a locked door, carrying a key),
%       whatever the rest of the world. The same extension for worlds drawn anew every
%       episode, where every whole percept is new; it ends once every such pair was
%       tried.
%
%   Options:
%     - depth(D): depth limit (default 15, paper footnote 8)
%     - node_cap(N): most nodes expanded (default 20000); node_cap(auto(K)): a cap that
%       grows with depth, at most K x (D + 1) nodes expanded by the end of depth D
%       (the expansions of depths 0..D), so a search that widens early (a wrong model
%       inventing percepts) stops early, and a long plan through few states gets room
%       in proportion to its length
%     - actions(As): the actions to try, in order (default: the model's actions, in its
%       environment's order; vocabulary:model_actions/2)
%     - unknown(prune|keep): what to do with a predicted percept holding `unknown`
%       cells (default prune: a dead end; see the module comment)
%     - fail(FailModel): a predicted percept that passes FailModel's induced test
%       (goal:goal_holds(FailModel, Percept): the failure test, learned from episodes
%       that ended without reward) is a dead end: never expanded, never a goal (the
%       target of `unpredicted` only where its unknown cells read as before the step
%       pass it too: failing_known/3)
%     - heuristic(none|distance): breadth-first (none, the default, the paper's), or
%       with a learned goal test best-first on plan length plus a lower bound on the
%       actions left read from the goal test (distance; see "Best first" below), which
%       finds plans as short in fewer nodes where the goal's distance guides it
%     - states(whole|view): what a state of the search is: the whole percept (whole,
%       the default) or, where the view is egocentric (odd, not wrapping, the agent at
%       its centre) and the goal the learned test, `local` or `unpredicted`, a pose over
%       the start percept and the cells that differ from it (view: plan_view.pl), whose
%       successors cost the cells the laws compute specially, not the view's size; the
%       same plans (see "States" below)
%     - merge_movable(none|on_cap|always): with a local/2 goal, whole states and
%       breadth-first search (our extension, default none): states that differ only
%       where grid cells outside the neighbourhood Cells hold an object the agent has
%       put down or taken up (or a label changed in place, a door; or in attributes
%       nothing reads) are one state of the search, the first met (see "Merged
%       states" below): `always`; `on_cap`, only in a second search where the node cap
%       stopped the first, over whole percepts (so where it does not, the same search)
%     - merge_unread(Bool): with the learned goal test over whole states, states that
%       differ only in attributes nothing reads are one state (default false; see
%       unread_mask/4): exact, the same plan lengths in fewer nodes
%     - successor(:Pred): call(Pred, Percept, Action, Next) instead of the model's
%       tree:predict_percept(Model, Percept, Action, Next) (for tests)
%
%   Result is a dict `_{status:S, actions:As, nodes:N, depth:D, exhausted:E, merged:B}`
%   where S is `found` (As is the plan), `none` (the reachable predicted space holds no goal
%   within the depth limit), `capped` (the node cap stopped the search) or `memory`
%   (the search's states outgrew Prolog's stack before the cap: given up, N is -1). As
%   is [] unless found. E is `true` when S is `none` and the depth limit cut no path
%   short: every state the predictions reach from Start was searched, so a search
%   from any of them, with the same model and goal, finds none too (the agent need not
%   search again after a step its model predicted right); otherwise `false`. B is true
%   when the result is that of a search whose states were merged (merge_movable), N
%   then the nodes of both searches where there were two.
plan(Model, Start, Goal, M:Options, Result) :-
    option(depth(MaxDepth), Options, 15),
    option(node_cap(Cap), Options, 20000),
    (   option(actions(Actions0), Options)
    ->  Actions = Actions0
    ;   model_actions(Model, Actions)
    ),
    option(states(States), Options, whole),
    must_be(oneof([whole, view]), States),
    (   option(successor(Succ), Options)
    ->  Step = list_step(M:Succ),
        Kind = whole
    ;   States == view, view_states(Model, Start, Goal, Ctx)
    ->  Kind = view(Ctx),
        Step = view_step(Ctx, Model)
    ;   whole_step(Model, Start, Step),
        Kind = whole
    ),
    option(unknown(Unknown0), Options, prune),
    must_be(oneof([prune, keep]), Unknown0),
    (   exploring(Goal) -> Unknown = keep ; Unknown = Unknown0 ),
    goal_check(Goal, Model, Kind, Check0),
    (   option(fail(FailModel), Options)
    ->  kind_test(Kind, FailModel, FailTest)
    ;   FailTest = none
    ),
    Check = check(Check0, FailTest, Unknown, Kind),
    option(heuristic(Heur), Options, none),
    must_be(oneof([none, distance]), Heur),
    start_state(Kind, Start, StartT),
    (   Heur == distance, Goal == learned, distance_spec(Model, Kind, Spec0)
    ->  resolve_objects(Spec0, Model, StartT, Spec1),
        absent_bounds(Spec1, Model, Spec),
        Search = best_first(Spec)
    ;   Search = bfs
    ),
    option(merge_movable(Merge), Options, none),
    must_be(oneof([none, on_cap, always]), Merge),
    (   option(fail(FailM), Options) -> true ; FailM = none ),
    MaskOf = merge_mask(Goal, Kind, Search, Model-FailM, StartT),   % made only where needed
    option(merge_unread(Unread), Options, false),
    must_be(boolean, Unread),
    (   Merge == always
    ->  call(MaskOf, First)
    ;   Unread == true, Goal == learned, Kind == whole,
        unread_mask(Model, FailM, StartT, First0)
    ->  First = First0
    ;   First = none
    ),
    Run = run(Search, StartT, MaxDepth, Cap, Actions, Step, Check),
    run_search(Run, First, Status1, Plan1, Nodes1, Cut1),
    (   Merge == on_cap, Status1 == capped,
        call(MaskOf, Mask), Mask \== none
    ->  run_search(Run, Mask, Status, Plan, Nodes2, Cut),
        (   Nodes2 < 0 -> Nodes = Nodes2 ; Nodes is Nodes1 + Nodes2 ),
        Merged = true
    ;   Status = Status1, Plan = Plan1, Nodes = Nodes1, Cut = Cut1,
        (   ( First == none ; First = unread(_) ) -> Merged = false ; Merged = true )
    ),
    goal_done(Check0),
    note_use(Kind, Model, Start, Nodes, Actions),
    length(Plan, Len),
    (   Status == none, Cut == false -> Exhausted = true ; Exhausted = false ),
    Result = _{status:Status, actions:Plan, nodes:Nodes, depth:Len, exhausted:Exhausted,
               merged:Merged}.

%   run_search(+Run, +Mask, -Status, -Plan, -Nodes, -Cut): one search, its states
%   merged by Mask (none: each state itself); Cut whether a path was cut short
run_search(run(Search, StartT, MaxDepth, Cap, Actions, Step, Check), Mask, Status, Plan,
           Nodes, Cut) :-
    seen_new(Mask, Seen),
    nb_setval(lead1_plan_cut, false),
    catch(search(Search, StartT, MaxDepth, Cap, Actions, Step, Check, Seen, Status, Plan,
                 Nodes),
          E, true),
    seen_destroy(Seen),
    (   var(E) -> true
    ;   out_of_stack(E) -> Status = memory, Plan = [], Nodes = -1
    ;   throw(E)
    ),
    nb_getval(lead1_plan_cut, Cut).

%   depth_cut: the depth limit left a state unexpanded (a path cut short), so a `none`
%   says nothing of the states beyond it (plan/5's `exhausted`)
depth_cut :-
    nb_setval(lead1_plan_cut, true).

%   out_of_stack(+E): E is the error of a search whose frontier outgrew Prolog's stack
%   (a wide search over big states: MultiRoom's 49 x 49 view, 2,402 values a state, ran
%   past the default 1 GB within its node cap). Such a search is given up as the node
%   cap gives one up (status `memory`), its frontier freed by the unwinding, so the
%   agent goes on as after a capped search instead of stopping on the error.
out_of_stack(error(resource_error(stack), _)).

%   goal_check(+Goal, +Model, +Kind, -Check): what satisfies/3 tests a state against.
%   States are percepts as compounds p(V1, ..., VN) (Kind `whole`) or view states
%   (Kind view(Ctx)); see "States" below.
goal_check(percept(G), _, _, equal(GT)) :- !,
    GT =.. [p|G].
goal_check(learned, Model, Kind, learned(Test)) :- !,
    kind_test(Kind, Model, Test).
goal_check(novel, Model, _, novel(Model, F, Ps)) :- !,
    failed_cells(Model, F),
    partial_cells(Model, Ps).
goal_check(unpredicted, Model, _, unpredicted(F, Ps)) :- !,
    failed_cells(Model, F),
    partial_cells(Model, Ps).
goal_check(local(Cells, Keys), Model, Kind, Check) :- !,
    goal_check(local(Cells, Keys, none), Model, Kind, Check).
goal_check(local(Cells0, Keys, Frontier), Model, _, local(Cells, T, F, FS, Ps)) :- !,
    failed_cells(Model, F),
    partial_cells(Model, Ps),
    key_cells(Cells0, Plain),
    must_be(list(positive_integer), Plain),
    key_reading(Cells0, Model, Cells),
    frontier_spec(Frontier, FS),
    trie_new(T),
    forall(member([A|Vs], Keys),
           ( read_key(Cells, Vs, K),
             (   trie_insert(T, [A|K]) -> true ; true )   % read alike: one key
           )).
goal_check(Goal, _, _, _) :-
    domain_error(plan_goal, Goal).

%   kind_test(+Kind, +Model, -Test): Model's goal test in the form Kind's states take
kind_test(whole, Model, Test) :- goal_state_test(Model, Test).
kind_test(view(_), Model, Test) :- goal_view_test(Model, Test).

satisfies(equal(G), _, P) :- P == G.
satisfies(learned(Test), Kind, P) :- test_holds(Kind, Test, P).
satisfies(novel(Model, F, _), Kind, P) :-
    (   open_unknown(Kind, F, P)
    ->  true
    ;   P =.. [_|List],
        \+ goal:seen_percept(Model, List)
    ).
satisfies(unpredicted(F, _), Kind, P) :-
    open_unknown(Kind, F, P).
satisfies(local(_, _, F, _, _), Kind, P) :-
    open_unknown(Kind, F, P).

%   failed_cells(+Model, -Cells): the cells proved to have no tree within MaxDepth
%   (tree:cell_status/3), ordered. More experience cannot give them one, so the
%   `unknown` they predict everywhere is no experience the agent lacks: an exploration
%   goal that counted it would be met by any step at all (the native view's DoorKey-5x5
%   seed 8303: the cell left of the agent, which a turn fills from the map's memory or
%   the new view, has no consistent tree, and the agent turned left for 250 steps).
%   A `partial` cell (action_fallback: a tree for some actions only) counts too: the
%   unknown its failed actions predict is no experience the agent lacks either.
failed_cells(Model, Cells) :-
    findall(C, ( tree:cell_status(Model, C, failed(_))
               ; tree:cell_status(Model, C, partial(_, _)) ), Cs),
    sort(Cs, Cells).

%   partial_cells(+Model, -Cells): the cells with a tree for some actions only
%   (tree:cell_status/3 `partial`: action_fallback), ordered
partial_cells(Model, Cells) :-
    findall(C, tree:cell_status(Model, C, partial(_, _)), Cs),
    sort(Cs, Cells).

%   open_unknown(+Kind, +Failed, +State): a cell of State but the Failed ones is
%   `unknown` (view states: any cell; plan_view.pl has no cell of its own to skip)
open_unknown(Kind, [], S) :- !,
    has_unknown(Kind, S).
open_unknown(whole, F, P) :- !,
    arg(I, P, unknown),
    \+ ord_memberchk(I, F), !.
open_unknown(Kind, _, S) :-
    has_unknown(Kind, S).

%   test_holds(+Kind, +Test, +State): State passes the goal (or failure) test Test
test_holds(whole, Test, P) :-
    state_test_holds(Test, P).
test_holds(view(Ctx), Test, S) :-
    view_test_holds(Test, access(plan_view:view_value(Ctx, S),
                                 plan_view:view_cell_of(Ctx, S),
                                 plan_view:view_percept(Ctx, S))).

%   has_unknown(+Kind, +State): some cell of State is `unknown` (no prediction)
has_unknown(whole, P) :-
    arg(_, P, unknown), !.
has_unknown(view(Ctx), S) :-
    view_has_unknown(Ctx, S).

%   node_key(+Check, +Percept, -Key): with a local/2 goal, Percept's neighbourhood key
%   (local_key/4), read once for all the actions expanded from it; else `none`
node_key(check(local(Cells, _, _, _, _), _, _, Kind), P, K) :- !,
    local_key(Kind, Cells, P, K).
node_key(_, _, none).

%   untried(+Check, +Key, +Action): with a local/2 goal, Action was never taken in the
%   neighbourhood whose key (node_key/3) is Key
untried(check(local(_, T, _, _, _), _, _, _), K, A) :-
    K \== none,
    \+ trie_lookup(T, [A|K], _).

%   unknowable(+Check, +State): an exploration search's State holds `unknown` in a
%   partial cell (partial_cells/2: what its failed actions do). No experience can
%   predict it, and the model's laws carry it to other cells at the next steps, where
%   it would read as an outcome the agent has not seen: ObstructedMaze-2Dlh's cell in
%   front after a box's toggle (what the box held), turned into the cell beside by a
%   `left`, made [toggle, left] the nearest "unpredicted" outcome wherever the agent
%   stood, and it toggled in place until the episode ran out. So such a state is not a
%   node of the search. (A cell failed for every action is left alone: its `unknown`
%   follows every step, and pruning it would leave no state to search.)
unknowable(check(Goal, _, _, whole), P) :-
    exploration_partial(Goal, Ps),
    member(I, Ps),                      % the few partial cells, not the state's cells
    arg(I, P, unknown), !.

exploration_partial(local(_, _, _, _, Ps), Ps).
exploration_partial(novel(_, _, Ps), Ps).
exploration_partial(unpredicted(_, Ps), Ps).

exploring(novel).
exploring(unpredicted).
exploring(local(_, _)).
exploring(local(_, _, _)).

%   goal_done(+Check): free what goal_check/3 made
goal_done(local(_, T, _, _, _)) :- !, trie_destroy(T).
goal_done(_).

%   local_key(+Kind, +Cells, +State, -Key): State's values at Cells, in order (read as
%   the mission relates them, where Cells is related/2: key_reading/3)
local_key(Kind, related(Cells, _, Spec), S, K) :- !,
    local_key(Kind, Cells, S, K0),
    mission_key(Spec, K0, K).
local_key(whole, Cells, PT, K) :-
    cell_values(Cells, PT, K).
local_key(view(Ctx), Cells, S, K) :-
    maplist(view_value(Ctx, S), Cells, K).

%   A local/2 goal's cells may be related(Cells, Ring) (our extension, the agent's
%   mission_relations): the neighbourhood's values at Cells, a mission's slots and the
%   cells Ring among them, are read with the slots replaced by which of the mission's
%   objects each other value holds, and the Ring cells' labels by the objects they hold
%   together (goal:mission_key/3). The keys tried are given as values at Cells and
%   read the same way, so an action taken facing the mission's door under one mission
%   is tried under every mission, facing that mission's door.

%   key_cells(+Cells, -Plain): the percept indices of a local/2 goal's cells
key_cells(related(Cells, _), Cells) :- !.
key_cells(Cells, Cells).

%   key_reading(+Cells0, +Model, -Cells): the cells as local_key/4 reads them
key_reading(related(Cells, Ring), Model, Reading) :- !,
    (   mission_key_spec(Model, Cells, Ring, Spec)
    ->  Reading = related(Cells, Ring, Spec)
    ;   Reading = Cells                 % no mission in the percept: the values
    ).
key_reading(Cells, _, Cells).

%   read_key(+Cells, +Values, -Key): a tried key's Values read as local_key/4 reads a
%   state's
read_key(related(_, _, Spec), Vs, K) :- !,
    mission_key(Spec, Vs, K).
read_key(_, Vs, Vs).

cell_values([], _, []).
cell_values([I|Is], PT, [V|Vs]) :-
    arg(I, PT, V),
    cell_values(Is, PT, Vs).

%   The frontier (goal local/3, an egocentric map's exploration): a state reached by
%   the plan whose next view would show cells never seen (Unseen). Which cells a view
%   shows is MiniGrid's own rule (its Grid.process_vis) run over the state's window:
%   from the agent's cell, row by row away from it, a cell is shown when the cell
%   beside it (towards the agent, or across on the same row) is shown and hides nothing
%   behind it; cells never seen and cells of the Opaque labels (walls, closed doors)
%   are taken to hide what lies behind them, so a cell counts only where the seen map
%   says for certain that the view reaches it. Where a wall hides a cell from a pose,
%   the pose does not count it, so the agent does not turn back and forth in front of
%   it. The next view shows these cells, where a plan to an action never taken in a
%   neighbourhood (local/2) only looks at the cells around the agent: at the start of
%   a native LavaGapS7 episode that was three left turns to face the cell behind the
%   agent, where one right turn shows the room's far side. A state's score is how
%   many never-seen cells its view would show; of the states of the first depth where
%   one shows at least Min, the search returns the first with the highest score, once
%   the depth is expanded (an action never taken, or an unknown cell, found on the way
%   is returned at once, as with local/2).
%
%   frontier_spec(+Frontier, -Spec): Spec is `none` or fs(Unseen, Opaque, Win, Min,
%   Best), Win the view's 49 cells (row by row, the farthest row first; the agent's
%   own at row 6, column 3) as map indices, 0 beyond the map; Best the best state so
%   far, best(Score, ReversedPlan) (changed in place, nb_setarg/3)
frontier_spec(none, none) :- !.
frontier_spec(frontier(Unseen, Opaque, Win, Min),
              fs(Unseen, Opaque, WinT, Min, best(0, []))) :-
    must_be(atom, Unseen),
    must_be(list(atom), Opaque),
    must_be(list(nonneg), Win),
    must_be(positive_integer, Min),
    length(Win, 49),
    WinT =.. [w|Win].

%   note_frontier(+Check, +State, +Rev): keep State's plan if its view would show
%   more never-seen cells than the best state's so far (and at least Min)
note_frontier(check(local(_, _, _, FS, _), _, _, Kind), S, Rev) :-
    FS = fs(_, _, _, Min, Best),
    !,
    arg(1, Best, Best0),
    frontier_score(FS, Kind, S, Score),
    (   Score >= Min, Score > Best0
    ->  nb_setarg(1, Best, Score),
        nb_setarg(2, Best, Rev)
    ;   true
    ).
note_frontier(_, _, _).

%   frontier_found(+Check, -Rev): the best frontier state's plan, if a state has one
frontier_found(check(local(_, _, _, fs(_, _, _, _, best(Score, Rev)), _), _, _, _), Rev) :-
    Score > 0.

%   frontier_score(+FS, +Kind, +State, -Score): the never-seen cells State's view shows
frontier_score(fs(Unseen, Opaque, Win, _, _), Kind, S, Score) :-
    length(Zs, 49), maplist(=(0), Zs),
    Mask =.. [m|Zs],
    setarg(46, Mask, 1),                % the agent's own cell (row 6, column 3)
    Ctx = vis(Unseen, Opaque, Win, Kind, S),
    vis_rows(6, Ctx, Mask),
    vis_count(1, Ctx, Mask, 0, Score).

%   vis_rows(+J, +Ctx, !Mask): Grid.process_vis's passes, rows J down to 0 (0 farthest)
vis_rows(J, Ctx, Mask) :-
    (   J < 0
    ->  true
    ;   vis_pass(0, 1, 5, J, Ctx, Mask),       % left to right
        vis_pass(6, -1, 1, J, Ctx, Mask),      % right to left
        J1 is J - 1,
        vis_rows(J1, Ctx, Mask)
    ).

%   vis_pass(+I, +Step, +Last, +J, +Ctx, !Mask): one pass along row J from column I to
%   Last: a shown cell that hides nothing shows the next one along and the two beyond
vis_pass(I, Step, Last, J, Ctx, Mask) :-
    (   Step * (I - Last) > 0
    ->  true
    ;   (   shown(I, J, Mask), clear(I, J, Ctx)
        ->  I1 is I + Step, show(I1, J, Mask),
            (   J > 0 -> J0 is J - 1, show(I1, J0, Mask), show(I, J0, Mask) ; true )
        ;   true
        ),
        I2 is I + Step,
        vis_pass(I2, Step, Last, J, Ctx, Mask)
    ).

shown(I, J, Mask) :- K is J*7 + I + 1, arg(K, Mask, 1).
show(I, J, Mask) :- K is J*7 + I + 1, setarg(K, Mask, 1).

%   clear(+I, +J, +Ctx): view cell (I, J) hides nothing behind it: the agent's own, or
%   a cell of the map seen and not of an Opaque label
clear(3, 6, _) :- !.
clear(I, J, vis(Unseen, Opaque, Win, Kind, S)) :-
    K is J*7 + I + 1,
    arg(K, Win, M),
    M > 0,
    state_value(Kind, S, M, V),
    V \== Unseen,
    \+ memberchk(V, Opaque).

vis_count(K, Ctx, Mask, N0, N) :-
    (   K > 49
    ->  N = N0
    ;   Ctx = vis(Unseen, _, Win, Kind, S),
        (   K =\= 46,                   % not the agent's own cell
            arg(K, Mask, 1), arg(K, Win, M), M > 0,
            state_value(Kind, S, M, Unseen)
        ->  N1 is N0 + 1
        ;   N1 = N0
        ),
        K1 is K + 1,
        vis_count(K1, Ctx, Mask, N1, N)
    ).

%   state_value(+Kind, +State, +Cell, -Value)
state_value(whole, PT, I, V) :-
    arg(I, PT, V).
state_value(view(Ctx), S, I, V) :-
    view_value(Ctx, S, I, V).

%   failing(+Check, +State): State passes the failure test of Check (if it has one).
failing(check(_, FailTest, _, Kind), P) :-
    FailTest \== none,
    test_holds(Kind, FailTest, P).

%   failing_known(+Check, +Parent, +State): State, reached from Parent, passes the
%   failure test. A target of a search for the unpredicted (explore `unpredicted`, whole
%   states) holds cells the model cannot predict, and what the failure test reads there
%   may be one of them (an unknown cell equals no label, so a negated literal on it
%   holds: Fetch's "carrying something that is not the mission's object" held where what
%   a pick-up carries was unknown, and the one step that would tell was never taken): it
%   fails only if the test holds too with its unknown cells read as they were in Parent
%   (what the step did not change), so a failure its known cells make (a `toggle` that
%   ends the episode) still prunes it. The states on the way are predicted whole, and
%   the failure test prunes them as in every search.
failing_known(Check, Parent, P) :-
    failing(Check, P),
    (   Check = check(unpredicted(F, _), _, _, whole),
        open_unknown(whole, F, P)
    ->  P =.. [Name|Vs],
        Parent =.. [_|Ps],
        maplist(as_before, Vs, Ps, Ws),
        Q =.. [Name|Ws],
        failing(Check, Q)
    ;   true
    ).

as_before(unknown, Before, V) :- !, V = Before.
as_before(V, _, V).

%   usable(+Check, +State): State may be a node of the search.
usable(check(_, _, keep, _), _) :- !.
usable(check(_, _, prune, Kind), P) :- \+ has_unknown(Kind, P).

search(bfs, Start, MaxDepth, Cap, Actions, Step, Check, Seen, Status, Plan, Nodes) :-
    seen_state(Seen, Start),
    bfs([Start-[]], 0, MaxDepth, Cap, Actions, Step, Check, Seen, 0, Status, Plan, Nodes).
search(best_first(Spec), Start, MaxDepth, Cap, Actions, Step, Check, Seen, Status, Plan,
       Nodes) :-
    seen_put(Seen, Start, 0),
    h_value(Spec, Start, H0),
    (   H0 == never                     % no goal reachable: none, the space searched
    ->  Status = none, Plan = [], Nodes = 0
    ;   push(H0, node(Start, 0, [], false), t, Q0),
        best_first(Q0, MaxDepth, Cap, Actions, Step, Check/Spec, Seen, 0, Status, Rev,
                   Nodes),
        reverse(Rev, Plan)
    ).

%   bfs(+Layer, +Depth, ...): Layer holds Percept-ReversedActions pairs at Depth.
bfs([], _, _, _, _, _, _, _, N, none, [], N) :- !.
bfs(_, D, Max, _, _, _, _, _, N, none, [], N) :-
    D >= Max, !,
    depth_cut.
bfs(Layer, D, Max, Cap, Actions, Step, Check, Seen, N0, Status, Plan, N) :-
    layer_cap(Cap, D, LayerCap),
    expand_layer(Layer, Actions, Step, Check, Seen, LayerCap, N0, N1, Next, Found),
    (   Found = found(Rev)
    ->  reverse(Rev, Plan), Status = found, N = N1
    ;   frontier_found(Check, Rev)
    ->  reverse(Rev, Plan), Status = found, N = N1
    ;   Found == capped
    ->  Status = capped, Plan = [], N = N1
    ;   D1 is D + 1,
        bfs(Next, D1, Max, Cap, Actions, Step, Check, Seen, N1, Status, Plan, N)
    ).

%   layer_cap(+Cap, +D, -LayerCap): the most nodes expanded by the end of depth D
layer_cap(auto(K), D, C) :- !, C is K * (D + 1).
layer_cap(C, _, C).

%   expand_layer(+Layer, ..., -NextLayer, -Found): Found is found(RevPlan), capped or none.
expand_layer([], _, _, _, _, _, N, N, [], none).
expand_layer([P-Rev|Layer], Actions, Step, Check, Seen, Cap, N0, N, Next, Found) :-
    (   N0 >= Cap
    ->  N = N0, Next = [], Found = capped
    ;   N1 is N0 + 1,
        node_key(Check, P, Key),
        expand_node(Actions, P, Key, Rev, Step, Check, Seen, Next, Next1, F),
        (   F = found(_)
        ->  N = N1, Next1 = [], Found = F
        ;   expand_layer(Layer, Actions, Step, Check, Seen, Cap, N1, N, Next1, Found)
        )
    ).

check_goal(check(Goal, _, _, _), Goal).

check_kind(check(_, _, _, Kind), Kind).

expand_node([], _, _, _, _, _, _, Next, Next, none).
expand_node([A|As], P, Key, Rev, Step, Check, Seen, Next, Tail, Found) :-
    call(Step, P, A, Q),
    (   untried(Check, Key, A), \+ failing(Check, Q)
    ->  Next = Tail, Found = found([A|Rev])     % blocked or not, as predicted: try it
    ;   Q \== P, seen_state(Seen, Q), usable(Check, Q), \+ unknowable(Check, Q),
        \+ failing_known(Check, P, Q)
    ->  check_goal(Check, Goal),
        check_kind(Check, Kind),
        (   satisfies(Goal, Kind, Q)
        ->  Next = Tail, Found = found([A|Rev])
        ;   note_frontier(Check, Q, [A|Rev]),
            Next = [Q-[A|Rev]|Next1],
            expand_node(As, P, Key, Rev, Step, Check, Seen, Next1, Tail, Found)
        )
    ;   expand_node(As, P, Key, Rev, Step, Check, Seen, Next, Tail, Found)
    ).


                 /*******************************
                 *            STATES            *
                 *******************************/

%   A state of the search is a percept as one compound p(V1, ..., VN), cells and
%   attributes in the percept's order: the compiled model (compiled_percept/4) reads
%   its cells with arg/3 and builds the successor in one head unification, and no list
%   is walked per state. The states met are kept by their hash (term_hash/2), each hash
%   with the first state met that has it; a state whose hash another state already has
%   (a collision) is kept whole in a second trie. So a lookup hashes the state once and
%   compares it with at most one stored state, where a trie of whole percepts walked
%   every cell. Each state has a value (its best plan length, for best-first search).

seen_new(seen(ByHash, Whole)) :-
    trie_new(ByHash),
    trie_new(Whole).

%   seen_new(+Mask, -Seen): the states met, each by itself (Mask `none`) or by its
%   merged form (mask/3: merged(Seen, Mask, Exact, Count), Seen the merged forms met,
%   each with a number (Count the numbers given), Exact each state met as its merged
%   form's number and what merging changed in it; merged_state/4)
seen_new(none, Seen) :- !,
    seen_new(Seen).
seen_new(unread(Free), unread(Seen, Free)) :- !,
    seen_new(Seen).
seen_new(Mask, merged(Seen, Mask, Exact, count(0))) :-
    seen_new(Seen),
    trie_new(Exact).

seen_destroy(unread(Seen, _)) :- !,
    seen_destroy(Seen).
seen_destroy(merged(Seen, _, Exact, _)) :- !,
    seen_destroy(Seen),
    trie_destroy(Exact).
seen_destroy(seen(ByHash, Whole)) :-
    trie_destroy(ByHash),
    trie_destroy(Whole).

%   seen_state(+Seen, +State) is semidet: State is new to the breadth-first search (by
%   its merged form, where Seen merges). A state merged into another that is not the
%   same state was cut from the search, as the depth limit cuts one: a `none` then
%   says nothing of what lay beyond it (plan/5's `exhausted` is false)
seen_state(seen(ByHash, Whole), S) :- !,
    seen_add(seen(ByHash, Whole), S).
seen_state(unread(Seen, Free), S) :- !,
    with_unread(Free, S, seen_add(Seen, S)).
seen_state(merged(Seen, Mask, Exact, Count), S) :-
    merged_state(Mask, S, M, Diff),
    merged_id(Seen, Count, M, Id, New),
    (   New == true
    ->  trie_insert(Exact, Id-Diff, 0)
    ;   trie_insert(Exact, Id-Diff, 0)  % S itself not met: merged into another
    ->  depth_cut,
        fail
    ).

%   merged_id(+Seen, +Count, +M, -Id, -New): Id is merged form M's number among the
%   merged forms met, New whether M was met just now (Count gives the numbers; a
%   merged search's Seen holds Id-M where seen/2 holds Value-State). A state is its
%   merged form and what merging changed in it, so Exact knows the states met by a
%   few cells each, not by a hash of the whole state (variant_sha1/2 of a 37 x 37
%   view was half a merged search's time: LockedRoom)
merged_id(seen(ByHash, Whole), Count, M, Id, New) :-
    term_hash(M, H),
    (   trie_lookup(ByHash, H, Id0-M0)
    ->  (   M0 == M
        ->  Id = Id0, New = false
        ;   trie_lookup(Whole, M, Id1)
        ->  Id = Id1, New = false
        ;   next_id(Count, Id), trie_insert(Whole, M, Id), New = true
        )
    ;   next_id(Count, Id), trie_insert(ByHash, H, Id-M), New = true
    ).

next_id(Count, Id) :-
    arg(1, Count, Id0),
    Id is Id0 + 1,
    nb_setarg(1, Count, Id).

%   seen_add(+Seen, +State) is semidet: add State; fails if it was met before
seen_add(seen(ByHash, Whole), S) :-
    term_hash(S, H),
    (   trie_lookup(ByHash, H, _-S0)
    ->  S0 \== S,
        trie_insert(Whole, S, 0)
    ;   trie_insert(ByHash, H, 0-S)
    ).

%   seen_get(+Seen, +State, -Value) is semidet: State's value, if it was met
seen_get(unread(Seen, Free), S, V) :- !,
    with_unread(Free, S, seen_get(Seen, S, V)).
seen_get(seen(ByHash, Whole), S, V) :-
    term_hash(S, H),
    trie_lookup(ByHash, H, V0-S0),
    (   S0 == S -> V = V0 ; trie_lookup(Whole, S, V) ).

%   seen_put(+Seen, +State, +Value): State met, with Value (added or updated)
seen_put(unread(Seen, Free), S, V) :- !,
    with_unread(Free, S, seen_put(Seen, S, V)).
seen_put(seen(ByHash, Whole), S, V) :-
    term_hash(S, H),
    (   trie_lookup(ByHash, H, _-S0)
    ->  (   S0 == S
        ->  trie_update(ByHash, H, V-S)
        ;   trie_update(Whole, S, V)
        )
    ;   trie_insert(ByHash, H, V-S)
    ).

%   seen_relax(+Seen, +State, +Value) is semidet: State was not met, or was met with a
%   value above Value; either way it is now met with Value. It is seen_get/3 and then
%   seen_put/3 with the state's form and hash computed once (a best-first search's
%   every successor: two copies and two hashes of a 37 x 37 view were a fifth of
%   LockedRoom's goal searches)
seen_relax(unread(Seen, Free), S, V) :- !,
    with_unread(Free, S, seen_relax(Seen, S, V)).
seen_relax(seen(ByHash, Whole), S, V) :-
    term_hash(S, H),
    (   trie_lookup(ByHash, H, V0-S0)
    ->  (   S0 == S
        ->  V0 > V,
            trie_update(ByHash, H, V-S)
        ;   trie_lookup(Whole, S, V1)
        ->  V1 > V,
            trie_update(Whole, S, V)
        ;   trie_insert(Whole, S, V)
        )
    ;   trie_insert(ByHash, H, V-S)
    ).

                 /*******************************
                 *        MERGED STATES         *
                 *******************************/

%   Option merge_movable(on_cap|always), for exploration to actions never taken in a
%   neighbourhood (local/2): an object the agent can carry multiplies the states of a
%   search by the places it can be put down. DoorKey-16x16 (a 31 x 31 view), the agent
%   carrying the key in the goal's room: the nearest untried action (stepping onto the
%   goal) is 20 actions away, and breadth-first search met 63,488 states before it,
%   most of them the key dropped somewhere on the way; the node cap (9,610) stopped
%   every such search, and the agent took random actions for hundreds of steps. What
%   that search looks for is read at the neighbourhood's cells (the agent's cell, the
%   one ahead, the attributes), so where an object lies beyond them does not change
%   which actions are untried there: two states that differ only in grid cells outside
%   the neighbourhood holding an object the agent has put down or taken up, read as
%   the floor it lay on (the stored steps say which labels: DoorKey's key_yellow on
%   empty), are merged, the first met kept. Its successors are computed whole, so every plan found is a path
%   the model predicts, as before; but not always the shortest (a merged state could
%   have been on a shorter way), and a search that finds none has not searched every
%   state, so it is not `exhausted`. Before any object was put down or taken up no
%   state is merged. Two more readings: a label a stored step changed in place (the
%   cell ahead the one grid cell changed, neither label held: a door opened, closed or
%   unlocked) reads as its class beyond the neighbourhood, so doors opened behind the
%   agent do not multiply the states either; and an attribute outside the
%   neighbourhood that nothing reads (free_attributes/6: a mission env's last action)
%   reads as one value. With `on_cap` the merged search runs only where the node cap
%   stopped the search over whole percepts: elsewhere the search, its plan and its
%   exhaustion proof are the same as without the option, at no cost (DoorKey-8x8, 70
%   episodes: the same rows in 19 s, against 39 s merging in every exploration).

%   merge_mask(+Goal, +Kind, +Search, +Model-FailModel, +Start, -Mask): mask(G, Keep,
%   Objects, Floor, Alike, Free) (grid cells 1..G; Keep the neighbourhood's cells,
%   ordered; Objects the labels read as Floor, ordered; Alike the labels changed in
%   place, each paired with the one its class reads as, ordered; Free the attributes
%   nothing reads: free_attributes/6), or none where nothing is merged
merge_mask(local(Cells, Keys, _), Kind, Search, Model, Start, Mask) :- !,
    merge_mask(local(Cells, Keys), Kind, Search, Model, Start, Mask).
merge_mask(local(Cells0, _), whole, bfs, Model-FailM, Start, Mask) :-
    vocabulary:model_vocabulary(Model, V),
    vocabulary:vocab_height(V, H), vocabulary:vocab_width(V, W),
    G is H * W,
    key_cells(Cells0, Cells),
    sort(Cells, Keep),
    movable_labels(Model, Start, G, Keep, Objects-Floor0, Alike),
    floor_class(Floor0, Alike, Floor),
    functor(Start, _, N),
    free_attributes(Model, [FailM], G, N, Keep, Free),
    ( Objects \== [] ; Alike \== [] ; Free \== [] ), !,
    Mask = mask(G, Keep, Objects, Floor, Alike, Free).
merge_mask(_, _, _, _, _, none).

%   floor_class(+Floor0, +Alike, -Floor): the label an object's cell reads as: the
%   floor's class where the floor is itself a label changed in place (a box toggled
%   away leaves `empty`, so `empty` reads as the box's class): else a put-down object
%   would read as `empty` among cells that read as the class, and where it lies would
%   still tell states apart (UnlockPickup seed 7300, its fourth episode: 34 merged
%   states a pose, one per place of the key, 4,488 in all, past the node cap of 4,410)
floor_class(Floor0, Alike, Floor) :-
    (   memberchk(Floor0-Class, Alike) -> Floor = Class ; Floor = Floor0 ).

%   movable_labels(+Model, +Start, +G, +Keep, -Objects-Floor, -Alike): Objects, the
%   labels of objects put down or taken up: a stored step changed a kept grid cell (the
%   agent's or the one ahead) to or from a label that an attribute (the percept's
%   arguments after the G grid cells) holds in Start or a stored next percept; Floor,
%   the label they most often replaced or left there (DoorKey's key_yellow on
%   `empty`); []-none if no step did. Alike: the labels a stored step changed in place,
%   a kept grid cell and no other grid cell changed and neither label held (a door
%   toggled open, closed or unlocked), as Label-Class pairs, Class the least label of
%   those such steps join (door_red_closed and door_red_open read alike). Kept per
%   state of the store
movable_labels(Model, Start, G, Keep, Objects-Floor, Alike) :-
    experience_state(Model, Gen, Count),
    functor(Start, _, N),
    Key = Model-Gen-Count-G-N-Keep,
    (   nb_current(lead1_plan_movable, Key0-Value), Key0 =@= Key
    ->  Value = Objects-Floor-Alike
    ;   G1 is G + 1,
        findall(L, ( (   P = Start
                     ;   experience_instance(Model, _, _, _, P)
                     ),
                     between(G1, N, I), arg(I, P, L) ),
                Ls),
        sort(Ls, Held),
        findall(Change, ( member(C, Keep), C =< G,
                          experience_instance(Model, _, P, _, Next),
                          arg(C, P, L0), arg(C, Next, L1), L0 \== L1,
                          label_change(Held, G, C, P, Next, L0, L1, Change) ),
                Changes),
        findall(Obj-Fl, member(moved(Obj, Fl), Changes), Pairs),
        pairs_keys(Pairs, Objs0), sort(Objs0, Objects),
        pairs_values(Pairs, Fls0), msort(Fls0, Fls), clumped(Fls, Counts),
        (   Counts == []
        ->  Floor = none
        ;   findall(NegK-F, ( member(F-K, Counts), NegK is -K ), Ranked0),
            keysort(Ranked0, [_-Floor|_])
        ),
        findall(L0-L1, member(in_place(L0, L1), Changes), Edges0),
        sort(Edges0, Edges),
        label_classes(Edges, Alike),
        nb_setval(lead1_plan_movable, Key-(Objects-Floor-Alike))
    ).

%   free_attributes(+Model, +Tests, +G, +N, +Keep, -Free): the attributes (indices
%   G+1..N) outside Keep that nothing reads: no tree of another cell tests or copies
%   one, and no term of the induced tests of the models Tests (the failure test's, the
%   goal test's; `none`: no test) names it. Their values change nothing the
%   model predicts elsewhere, nor which state fails, nor the neighbourhood's key, so
%   states that differ only there are one state exactly (a mission env's last action:
%   each of the seven actions made its own copy of every state). Where some tree reads
%   one (a coincidence of the experience, such as a law of `forward` reading the last
%   action), merging it would lose states: LockedRoom seed 7300 at its eighth episode,
%   204 merged states against a plan 27 actions long in the whole search. A mission's
%   slots are left out: the laws keep them, so they are the same in every state
%   anyway. Kept per generation of the trees and failure test.
free_attributes(Model, Tests, G, N, Keep, Free) :-
    tree:model_generation(Model, Gen),
    foldl(add_test_terms, Tests, [], Terms),
    Key = Model-Gen-G-N-Keep-Terms,
    (   nb_current(lead1_plan_free, Key0-Free0), Key0 =@= Key
    ->  Free = Free0
    ;   vocabulary:model_vocabulary(Model, V),
        vocabulary:vocab_attributes(V, Ats),
        tree:tree_array(Model, N, Trees),
        G1 is G + 1,
        findall(J-C, ( between(1, N, C), arg(C, Trees, T), T \== no_tree,
                       tree_reads(T, J), J > G, J =\= C ),
                Reads),
        findall(I, ( between(G1, N, I), \+ ord_memberchk(I, Keep),
                     \+ memberchk(I-_, Reads),
                     K is I - G, nth1(K, Ats, Name),
                     \+ sub_atom(Name, 0, _, _, mission_),
                     \+ term_names(Terms, Name) ),
                Free),
        nb_setval(lead1_plan_free, Key-Free)
    ).

%   add_test_terms(+TestModel, +Terms0, -Terms): Terms0 and the terms of TestModel's
%   induced test (`none`: no test)
add_test_terms(none, Ts, Ts) :- !.
add_test_terms(M, Ts0, Ts) :-
    (   goal_rule_terms(M, Terms), Terms \== none
    ->  append(Ts0, Terms, Ts)
    ;   Ts = Ts0
    ).

%   Option merge_unread(true), with the learned goal test over whole states (our
%   extension): the search counts two states that differ only in attributes nothing
%   reads (no law of another cell, no term of the goal or failure test: a mission
%   env's last action, where neither test names it) as one state. Their successors
%   differ only there, and so do their goal and failure verdicts, so this is exact: the
%   same plan lengths, in fewer nodes (each action leaves its own last action on a
%   state, up to seven copies of each). It fails where no attribute is unread.
unread_mask(Model, FailM, Start, unread(Free)) :-
    vocabulary:model_vocabulary(Model, V),
    vocabulary:vocab_height(V, H), vocabulary:vocab_width(V, W),
    G is H * W,
    functor(Start, _, N),
    N > G,
    free_attributes(Model, [FailM, Model], G, N, [], Free),
    Free \== [].

%   with_unread(+Free, +State, :Goal) is semidet: Goal, once, on State with its unread
%   attributes Free read as one (`-`: the state's form, which the tries store a copy
%   of), and State as it was afterwards. The form is State itself changed in place by
%   setarg/3, not a copy of it (a copy of a 37 x 37 view for every successor of a goal
%   search was a seventh of LockedRoom's); failing, Goal's backtracking undoes the change
with_unread(Free, S, Goal) :-
    unread_set(Free, S, Olds),
    once(Goal),
    unread_restore(Free, Olds, S).

unread_set([], _, []).
unread_set([I|Is], S, [X|Xs]) :-
    arg(I, S, X),
    setarg(I, S, -),
    unread_set(Is, S, Xs).

unread_restore([], [], _).
unread_restore([I|Is], [X|Xs], S) :-
    setarg(I, S, X),
    unread_restore(Is, Xs, S).

%   term_names(+Terms, +Name): a literal of Terms reads attribute Name
term_names(Terms, Name) :-
    member(Term, Terms), member(L, Term),
    (   L = attr(Name, _) ; L = no_attr(Name, _)
    ;   L = obj_in(_, Name) ; L = no_obj_in(_, Name)
    ), !.

%   tree_reads(+Tree, -J) is nondet: Tree tests or copies percept index J
tree_reads(leaf(copy(J)), J).
tree_reads(split(cell(J), _, _), J).
tree_reads(split(_, Bs, _), J) :-
    member(_-T, Bs), tree_reads(T, J).
tree_reads(split(_, _, O), J) :-
    O \== none, tree_reads(O, J).

%   label_change(+Held, +G, +C, +P, +Next, +L0, +L1, -Change) is semidet: what the
%   step P -> Next did at kept cell C (L0 to L1): moved(Object, Floor), an object put
%   down on Floor or taken up from it, or in_place(L0, L1), the one grid cell changed
label_change(Held, _, _, _, _, L0, L1, moved(L1, L0)) :-
    ord_memberchk(L1, Held), \+ ord_memberchk(L0, Held), !.
label_change(Held, _, _, _, _, L0, L1, moved(L0, L1)) :-
    ord_memberchk(L0, Held), \+ ord_memberchk(L1, Held), !.
label_change(Held, G, C, P, Next, L0, L1, in_place(L0, L1)) :-
    \+ ord_memberchk(L0, Held), \+ ord_memberchk(L1, Held),
    \+ ( between(1, G, I), I =\= C,
         arg(I, P, X), arg(I, Next, Y), X \== Y ).

%   label_classes(+Edges, -Alike): the classes the pairs Edges join, as Label-Least
%   pairs ordered by Label, Least the least label of the class
label_classes(Edges, Alike) :-
    foldl(join_edge, Edges, [], Classes),
    findall(L-Least, ( member(Class, Classes), Class = [Least|_], member(L, Class) ),
            Alike0),
    sort(Alike0, Alike).

join_edge(A-B, Classes0, [Class|Rest]) :-
    partition(holds_either(A, B), Classes0, Joined, Rest),
    append([[A, B]|Joined], All),
    sort(All, Class).

holds_either(A, B, Class) :-
    (   memberchk(A, Class) -> true ; memberchk(B, Class) ).

%   merged_state(+Mask, +State, -Merged, -Diff): State with every grid cell outside the
%   kept ones that holds an object read as the floor, and one that holds a label changed
%   in place read as its class (a few cells: the objects lying about, the doors); Diff
%   the cells so read, I-Label with State's label, so that Merged and Diff together
%   are State
merged_state(mask(G, Keep, Objects, Floor, Alike, Free), S, M, Diff) :-
    findall(I-(-), member(I, Free), Is1),
    findall(I-Floor, ( member(L, Objects), arg(I, S, L), I =< G,
                       \+ ord_memberchk(I, Keep) ),
            Is0, Is1),
    findall(I-Class, ( member(L-Class, Alike), L \== Class, arg(I, S, L), I =< G,
                       \+ ord_memberchk(I, Keep) ),
            Is, Is0),
    (   Is == []
    ->  M = S, Diff = []
    ;   findall(I-L, ( member(I-_, Is), arg(I, S, L) ), Diff),
        duplicate_term(S, M),
        set_floor(Is, M)
    ).

set_floor([], _).
set_floor([I-L|Is], M) :-
    setarg(I, M, L),
    set_floor(Is, M).

                 /*******************************
                 *   BEST FIRST, FROM THE GOAL   *
                 *******************************/

%   Option heuristic(distance), with a learned goal test (our extension): the nodes are
%   expanded in order of F = G + H, G the plan's length so far and H a lower bound on
%   the actions left, read from the goal test: a literal near(L, D) needs a cell
%   labelled L at distance D from the agent, and if the nearest cell labelled L (or
%   unknown, which may be L) is at distance D', at least |D' - D| actions (within(L, D):
%   D' - D; at(DR, DC, L): |D' - (|DR| + |DC|)|; none_within: 0; a mission model's
%   obj_at(K, DR, DC) and obj_within(K, D) as at and within, L any label that holds the
%   mission's object K; obj_in(K, carrying), where the agent carries no K, the distance
%   of the nearest cell holding K: one step less brings it ahead, and a pick-up takes
%   it; other mission literals: 0); a conjunction needs
%   the most of its literals, a disjunction the least of its terms. It assumes that a
%   label's distance from the agent changes by at most one per action (a move shifts
%   the view by one cell, a turn keeps every distance) and that no action makes a label
%   appear nearer: true of the paper's worlds and MiniGrid's moves; with it H is
%   admissible and consistent, so the plans found are shortest, as breadth-first ones.
%   A literal whose label no cell holds (nor `unknown`) and no class leaf of the trees
%   predicts bounds its term by `never` (absent_bounds/3): no successor holds the label
%   either, so a state with every term `never` is a dead end, and a search from one is
%   `none` at once, its space searched whole.
%   Nodes of equal F are expanded in the order met (F buckets, an assoc); a node met
%   again by a shorter way is queued again (Seen maps a percept to its shortest G).
%   The goal is tested where a node is met; such a node with G = F (the least F
%   queued) is a shortest plan at once, else it is queued and returned when reached.
%   node_cap(auto(K)) caps by K x (F + 1), F standing for the depth.

%   distance_spec(+Model, +Kind, -Spec) is semidet: the goal test as
%   spec(Terms, H, W, A-Dists, Kind), each term a list of lit(Label, Kind, D), Dists the
%   cells' distances from the view's centre cell A, Kind the states' kind; fails
%   without a goal test or view shape
distance_spec(Model, Kind, spec(Terms, H, W, A0-D0, Kind)) :-
    goal:rule_(Model, Rule),
    catch(goal:goal_model_shape(Model, H, W), _, fail),
    goal:mission_layout(Model, H, W, Layout),
    maplist(term_lits(Layout), Rule, Terms),
    A0 is (H // 2) * W + W // 2,            % the agent's cell of an egocentric view
    distances(H, W, A0, D0).

term_lits(Layout, Term, Lits) :-
    foldl(lit_bound(Layout), Term, [], Lits).

%   a mission model's relations bound as the grid's literals do, the label being "any
%   label that holds the mission's object K" (obj(Desc)): obj_at(K, DR, DC) needs it at
%   distance |DR| + |DC|, obj_within(K, D) within D (whole-percept states only)
lit_bound(Layout, F, L0, L) :-
    goal:lit_term(F, T),
    (   T = near(Lab, D) -> L = [lit(Lab, near, D, 0)|L0]
    ;   T = within(Lab, D) -> L = [lit(Lab, within, D, 0)|L0]
    ;   T = at(DR, DC, Lab) -> D is abs(DR) + abs(DC), L = [lit(Lab, near, D, 0)|L0]
    ;   T = obj_at(K, DR, DC), mission_desc(Layout, K, Desc)
    ->  D is abs(DR) + abs(DC), L = [lit(obj(Desc), near, D, 0)|L0]
    ;   T = obj_within(K, D), mission_desc(Layout, K, Desc)
    ->  L = [lit(obj(Desc), within, D, 0)|L0]
    ;   T = obj_in(K, carrying), mission_desc(Layout, K, Desc),
        Layout = mission(_, _, _, Targets), memberchk(carrying-I, Targets)
    ->  L = [lit(obj(Desc), carried(I), 0, 0)|L0]
    ;   L = L0                              % none_within, attr, ...: no bound
    ).

mission_desc(mission(_, _, Objects, _), K, Desc) :-
    memberchk(K-Desc, Objects).

%   resolve_objects(+Spec0, +Model, +Start, -Spec): Spec0 with each mission object
%   obj(Desc) read as the labels that hold it, labels(Ls), under Start's mission (a
%   search's states keep the mission's slots): the labels of the model's vocabulary
%   and of Start with every feature value the slots name, so that a state's bound scans
%   for a few labels instead of testing every cell's features. A mission that names
%   no feature of the object bounds nothing (labels([])). What h_value/3 reads of
%   whole states (view states bound no mission literal)
resolve_objects(spec(Terms0, H, W, AD, whole), Model, Start, spec(Terms, H, W, AD, whole)) :- !,
    (   catch(vocabulary:model_vocabulary(Model, V), _, fail)
    ->  vocabulary:vocab_labels(V, VLs)
    ;   VLs = []
    ),
    Start =.. [_|SLs],
    append(VLs, SLs, Ls0),
    sort(Ls0, Labels),
    maplist(maplist(resolve_lit(Start, Labels)), Terms0, Terms).
resolve_objects(Spec, _, _, Spec).

resolve_lit(Start, Labels, lit(obj(Desc), Kind, D, B), lit(labels(Ls), Kind, D, B)) :- !,
    goal:desc_values(Desc, Start, Vals),
    (   Vals == []
    ->  Ls = []
    ;   include(goal:object_label(Vals), Labels, Ls)
    ).
resolve_lit(_, _, Lit, Lit).

%   absent_bounds(+Spec0, +Model, -Spec): Spec0 with the bound of each literal whose
%   label no state holds (nor `unknown`) set to `never` where no leaf of Model's trees
%   predicts that label (class(L)): copy leaves only move the labels a state holds, so
%   none of its successors holds it either, and no goal of that term is reachable
%   (an egocentric map before the goal was seen: without it, a search of the whole
%   map). A label some leaf predicts (an opened door) keeps the bound 0, as do a
%   mission object's that names no label (labels([]), obj(_)); so does a label an
%   attribute holds (lit_h/6: a drop copies what is carried into the grid). Whole
%   states only: a view state's cells off the view keep the start's labels
absent_bounds(spec(Terms0, H, W, AD, whole), Model, spec(Terms, H, W, AD, whole)) :- !,
    predicted_labels(Model, Made),
    maplist(maplist(absent_bound(Made)), Terms0, Terms).
absent_bounds(Spec, _, Spec).       % view states: a label off the view may come back

absent_bound(Made, lit(L, K, D, _), lit(L, K, D, B)) :-
    (   made_label(L, Made) -> B = 0 ; B = never ).

made_label(obj(_), _) :- !.
made_label(labels([]), _) :- !.
made_label(labels(Ls), Made) :- !,
    member(L, Ls), ord_memberchk(L, Made), !.
made_label(L, Made) :-
    ord_memberchk(L, Made).

:- dynamic predicted_labels_/3.        % Model, Generation, Labels

%   predicted_labels(+Model, -Labels): the labels of the class leaves of Model's trees,
%   an ordered set, kept per model generation
predicted_labels(Model, Labels) :-
    tree:model_generation(Model, Gen),
    (   predicted_labels_(Model, Gen, Labels0)
    ->  Labels = Labels0
    ;   findall(L, ( tree:model_tree(Model, _, T), sub_term(class(L), T) ), Ls),
        sort(Ls, Labels),
        retractall(predicted_labels_(Model, _, _)),
        assertz(predicted_labels_(Model, Gen, Labels))
    ).

%   h_value(+Spec, +State, -H): the lower bound of a state (0 where nothing bounds)
h_value(spec(Terms, _, _, _-D0, view(Ctx)), S, Hv) :- !,
    foldl(term_h(view(Ctx, S), D0), Terms, inf, Hv0),
    (   Hv0 == inf -> Hv = 0 ; Hv = Hv0 ).
h_value(spec(Terms, H, W, A0-D0, whole), P, Hv) :-
    N is H * W,
    (   arg(A1, P, agent), A1 =< N -> A is A1 - 1 ; A is (H // 2) * W + W // 2 ),
    (   A == A0 -> Dists = D0 ; distances(H, W, A, Dists) ),
    foldl(term_h(P, N, Dists), Terms, inf, Hv0),
    (   Hv0 == inf -> Hv = 0 ; Hv = Hv0 ).

term_h(P, N, Dists, Lits, Min0, Min) :-
    foldl(lit_h(P, N, Dists), Lits, 0, Max),
    term_min(Min0, Max, Min).

term_h(VS, Dists, Lits, Min0, Min) :-
    foldl(lit_h(VS, Dists), Lits, 0, Max),
    term_min(Min0, Max, Min).

%   term_min(+Min0, +Max, -Min): the least bound of the terms so far (inf: no term yet;
%   never: no goal of those terms reachable)
term_min(inf, Max, Min) :- !, Min = Max.
term_min(never, Max, Min) :- !, Min = Max.
term_min(Min0, never, Min) :- !, Min = Min0.
term_min(Min0, Max, Min) :- Min is min(Min0, Max).

%   lit_max(+Max0, +B, -Max): the most any literal of a conjunction needs (never wins)
lit_max(never, _, Max) :- !, Max = never.
lit_max(_, never, Max) :- !, Max = never.
lit_max(Max0, B, Max) :- Max is max(Max0, B).

lit_h(VS, Dists, lit(L, Kind, D, IfNone), Max0, Max) :-
    (   nearest(VS, Dists, L, Near)
    ->  (   Kind == near -> B is abs(Near - D)
        ;   B is max(0, Near - D)
        )
    ;   B = IfNone
    ),
    lit_max(Max0, B, Max).

lit_h(P, N, Dists, lit(labels(Ls), carried(I), _, IfNone), Max0, Max) :- !,
    arg(I, P, C),
    (   ( C == unknown ; memberchk(C, Ls) )
    ->  B = 0
    ;   nearest(P, N, Dists, labels(Ls), Near)
    ->  B = Near                % Near - 1 steps to bring it ahead, then the pick-up
    ;   absent(IfNone, P, labels(Ls), B)
    ),
    lit_max(Max0, B, Max).
lit_h(P, N, Dists, lit(L, Kind, D, IfNone), Max0, Max) :-
    (   nearest(P, N, Dists, L, Near)
    ->  (   Kind == near -> B is abs(Near - D)
        ;   B is max(0, Near - D)
        )
    ;   absent(IfNone, P, L, B)
    ),
    lit_max(Max0, B, Max).

%   absent(+IfNone, +P, +L, -B): the bound of a literal whose label no grid cell of P
%   holds: IfNone, but 0 where an attribute of P holds it (what is carried, which a
%   drop puts in the grid)
absent(never, P, L, B) :-
    \+ state_holds(P, L), !,
    B = never.
absent(_, _, _, 0).

state_holds(P, labels(Ls)) :- !,
    member(L, Ls), arg(_, P, L), !.
state_holds(P, L) :-
    arg(_, P, L), !.

%   nearest(+P, +N, +Dists, +L, -D) is semidet: the least distance D from the agent of a
%   grid cell (arguments 1..N) of state P labelled L or unknown; fails if there is none.
%   The cells holding L, then those holding unknown, are found by arg/3 (a scan in C),
%   their distances read from Dists
nearest(view(_, _), _, obj(_), _) :- !,
    fail.                                   % no bound there: admissible
nearest(view(Ctx, S), Dists, L, Near) :- !,
    aggregate_all(min(D),
                  ( ( view_cell_of(Ctx, S, L, I) ; view_cell_of(Ctx, S, unknown, I) ),
                    arg(I, Dists, D) ),
                  Near0),
    Near0 \== inf,
    Near = Near0.
nearest(P, N, Dists, labels(Ls), Near) :- !,
    Ls \== [],
    aggregate_all(min(D),
                  ( member(L, [unknown|Ls]), arg(I, P, L), I =< N, arg(I, Dists, D) ),
                  Near0),
    Near0 \== inf,
    Near = Near0.
nearest(P, N, Dists, L, Near) :-
    aggregate_all(min(D),
                  ( ( arg(I, P, L) ; arg(I, P, unknown) ),
                    I =< N,
                    arg(I, Dists, D) ),
                  Near0),
    Near0 \== inf,
    Near = Near0.

:- dynamic distances_/2.

%   distances(+H, +W, +A, -Dists): Dists = d(D1, ..., DN), Di the distance of grid cell i
%   (1-based) of an H x W view from the agent's cell A (0-based), across a wrapping
%   view's edges as goal.pl measures them; kept per shape and agent cell
distances(H, W, A, Dists) :-
    (   distances_(H-W-A, Dists0)
    ->  Dists = Dists0
    ;   AR is A // W, AC is A mod W,
        N is H * W,
        findall(D,
                ( between(1, N, I),
                  R is (I - 1) // W, C is (I - 1) mod W,
                  DR is abs((R - AR + H // 2) mod H - H // 2),
                  DC is abs((C - AC + W // 2) mod W - W // 2),
                  D is DR + DC ),
                Ds),
        Dists =.. [d|Ds],
        assertz(distances_(H-W-A, Dists))
    ).

push(F, Node, Q0, Q) :-
    (   Q0 == t -> empty_assoc(E), put_assoc(F, E, [Node], Q)
    ;   get_assoc(F, Q0, Ns) -> put_assoc(F, Q0, [Node|Ns], Q)
    ;   put_assoc(F, Q0, [Node], Q)
    ).

%   best_first(+Queue, +MaxDepth, +Cap, +Actions, +Step, +Check/Spec, +Seen, +N0,
%              -Status, -RevPlan, -N)
best_first(Q0, Max, Cap, Actions, Step, CS, Seen, N0, Status, Rev, N) :-
    (   Q0 \== t, del_min_assoc(Q0, F, Batch, Q1)
    ->  reverse(Batch, Nodes),
        (   empty_assoc(Q1) -> Q2 = t ; Q2 = Q1 ),
        bf_nodes(Nodes, F, Q2, Max, Cap, Actions, Step, CS, Seen, N0, Status, Rev, N)
    ;   Status = none, Rev = [], N = N0
    ).

bf_nodes([], _, Q, Max, Cap, Actions, Step, CS, Seen, N0, Status, Rev, N) :-
    best_first(Q, Max, Cap, Actions, Step, CS, Seen, N0, Status, Rev, N).
bf_nodes([node(P, G, R, IsGoal)|Ns], F, Q, Max, Cap, Actions, Step, CS, Seen, N0,
         Status, Rev, N) :-
    layer_cap(Cap, F, C),
    (   seen_get(Seen, P, GB), GB < G               % met again by a shorter way
    ->  bf_nodes(Ns, F, Q, Max, Cap, Actions, Step, CS, Seen, N0, Status, Rev, N)
    ;   IsGoal == true
    ->  Status = found, Rev = R, N = N0
    ;   N0 >= C
    ->  Status = capped, Rev = [], N = N0
    ;   G >= Max
    ->  depth_cut,
        bf_nodes(Ns, F, Q, Max, Cap, Actions, Step, CS, Seen, N0, Status, Rev, N)
    ;   N1 is N0 + 1,
        G1 is G + 1,
        bf_expand(Actions, P, G1, R, F, Max, Step, CS, Seen, Q, Q1, Found),
        (   Found = found(Rev1)
        ->  Status = found, Rev = Rev1, N = N1
        ;   bf_nodes(Ns, F, Q1, Max, Cap, Actions, Step, CS, Seen, N1, Status, Rev, N)
        )
    ).

bf_expand([], _, _, _, _, _, _, _, _, Q, Q, none).
bf_expand([A|As], P, G1, R, F, Max, Step, Check/Spec, Seen, Q0, Q, Found) :-
    call(Step, P, A, S),
    (   S \== P,
        seen_relax(Seen, S, G1),
        usable(Check, S), \+ failing_known(Check, P, S)
    ->  check_goal(Check, Goal),
        check_kind(Check, Kind),
        (   satisfies(Goal, Kind, S)
        ->  (   G1 =< F
            ->  Q = Q0, Found = found([A|R])
            ;   push(G1, node(S, G1, [A|R], true), Q0, Q1),
                bf_expand(As, P, G1, R, F, Max, Step, Check/Spec, Seen, Q1, Q, Found)
            )
        ;   h_value(Spec, S, H),
            (   H == never                  % a dead end, whatever the depth limit
            ->  Q1 = Q0
            ;   F1 is G1 + H,
                F1 =< Max
            ->  push(F1, node(S, G1, [A|R], false), Q0, Q1)
            ;   depth_cut, Q1 = Q0
            ),
            bf_expand(As, P, G1, R, F, Max, Step, Check/Spec, Seen, Q1, Q, Found)
        )
    ;   bf_expand(As, P, G1, R, F, Max, Step, Check/Spec, Seen, Q0, Q, Found)
    ).

                 /*******************************
                 *     COMPILED PREDICTION      *
                 *******************************/

:- dynamic
    compiled_generation/2,              % Model, tree:model_generation/2 compiled
    compiled_specs/4,                   % Model, Action, N, the specialised trees compiled
    plan_use/3,                         % Model, Generation-N, its predictions so far
    compiled_percept/4,                 % Model, Action, PerceptCompound, NextList
    view_generation/2,                  % Model, generation the view laws are of
    view_law_/3.                        % Model, Action, Law (plan_view:view_law/5)

%!  compiled_predict(+Model, +Percept:list, +Action, -Next:list) is det.
%
%   tree:predict_percept/4 through the compiled trees (compiled now if the trees changed).
compiled_predict(Model, Percept, Action, Next) :-
    ensure_compiled(Model, Percept),
    PT =.. [p|Percept],
    compiled_step(Model, PT, Action, NT),
    NT =.. [p|Next].

%!  view_path(+Model, +Percept:list, +Actions:list, -Percepts:list) is semidet.
%
%   The percepts predicted along Actions from Percept through view states (option
%   states(view)), each read back whole: what the search's states show (for tests, to
%   hold them to compiled_predict/4). Fails where view states do not apply.
view_path(Model, Percept, Actions, Percepts) :-
    view_states(Model, Percept, learned, Ctx),
    view_start(Ctx, S0),
    foldl(view_path_step(Ctx, Model), Actions, Percepts, S0, _).

view_path_step(Ctx, Model, A, P, S0, S) :-
    view_step(Ctx, Model, S0, A, S),
    view_percept(Ctx, S, PT),
    PT =.. [p|P].

%   compiled_step(+Model, +State, +Action, -Next): the successor state
compiled_step(Model, PT, Action, NT) :-
    (   compiled_percept(Model, Action, PT, NT0)
    ->  NT = NT0
    ;   PT =.. [p|Percept],                                 % an action the model lacks
        tree:predict_percept(Model, Percept, Action, Next),
        NT =.. [p|Next]
    ).

%   whole_step(+Model, +Start, -Step): the successor of whole percepts: through the
%   compiled clauses, or by walking the trees (read once, model_trees/3) for the first
%   predictions of a generation of them (lazy_step/7). Compiling costs about what a few
%   hundred walks cost more than as many compiled predictions. Most searches of a
%   learning agent, one after every update that changed a tree, predict a few dozen
%   percepts (task 10: 18 a search on average), and compiling every new generation was
%   four fifths of the planner's CPU there; other runs search one generation for
%   thousands (task 8). So a generation is compiled at once if the one before it was
%   searched for more than interpret_limit/1 predictions (plan_use/3, estimated as the
%   nodes expanded times the actions), else once its searches have walked that many.
%   Either way the same percepts: the clauses are compiled from the same trees.
whole_step(Model, Start, Step) :-
    tree:model_generation(Model, Gen),
    length(Start, N),
    interpret_limit(Limit),
    (   compiled_generation(Model, Gen-N)
    ->  Step = compiled_step(Model)
    ;   plan_use(Model, GN, Used), GN == Gen-N
    ->  Left is max(0, Limit - Used),
        model_trees(Model, N, CTs),
        Step = lazy_step(Model, Start, CTs, left(Left))
    ;   plan_use(Model, _, Used), Used > Limit
    ->  ensure_compiled(Model, Start),
        Step = compiled_step(Model)
    ;   model_trees(Model, N, CTs),
        Step = lazy_step(Model, Start, CTs, left(Limit))
    ).

%   the predictions a generation of the trees is walked for before it is compiled
interpret_limit(256).

%   note_use(+Kind, +Model, +Start, +Nodes, +Actions): a search of whole states
%   expanded Nodes nodes, each predicted for Actions: added to its generation's use
note_use(Kind, Model, Start, Nodes, Actions) :-
    (   Kind == whole, Nodes > 0
    ->  tree:model_generation(Model, Gen),
        length(Start, N),
        length(Actions, NA),
        (   plan_use(Model, GN, U0), GN == Gen-N -> true ; U0 = 0 ),
        U is U0 + Nodes * NA,
        retractall(plan_use(Model, _, _)),
        assertz(plan_use(Model, Gen-N, U))
    ;   true
    ).

%   lazy_step(+Model, +Start, +CTs, +Left, +State, +Action, -Next): Left (mutable)
%   holds the walks left, or `compiled`
lazy_step(Model, Start, CTs, Left, PT, A, NT) :-
    arg(1, Left, K),
    (   K == compiled
    ->  compiled_step(Model, PT, A, NT)
    ;   K > 0
    ->  K1 is K - 1,
        nb_setarg(1, Left, K1),
        functor(CTs, _, N),
        functor(NT, p, N),
        walk_cells(1, N, CTs, PT, A, NT)
    ;   ensure_compiled(Model, Start),
        nb_setarg(1, Left, compiled),
        compiled_step(Model, PT, A, NT)
    ).

%   walk_cells(+C, +N, +CTs, +PT, +A, +NT): cells C..N of NT predicted by their trees
%   (tree:predict_percept/4's walk: `unknown` for a cell without a tree)
walk_cells(C, N, CTs, PT, A, NT) :-
    (   C > N
    ->  true
    ;   arg(C, CTs, T),
        arg(C, NT, V),
        (   var(T) -> V = unknown ; tree_prediction(T, PT, A, V) ),
        C1 is C + 1,
        walk_cells(C1, N, CTs, PT, A, NT)
    ).

%   start_state(+Kind, +Start, -State): the search's first state
start_state(whole, Start, StartT) :-
    StartT =.. [p|Start].
start_state(view(Ctx), _, S) :-
    view_start(Ctx, S).

%   view_step(+Ctx, +Model, +State, +Action, -Next): the successor view state (for an
%   action without a law, through the whole percept: the trees' own prediction)
view_step(Ctx, Model, S, A, S1) :-
    (   plan_view:view_step(Ctx, S, A, S1)
    ->  true
    ;   view_percept(Ctx, S, PT),
        PT =.. [p|Percept],
        tree:predict_percept(Model, Percept, A, Next),
        NT =.. [p|Next],
        S = vs(R, OY, OX, _, _),
        percept_view_state(Ctx, R-OY-OX, NT, S1)
    ).

%   view_states(+Model, +Start, +Goal, -Ctx) is semidet: the context of view states
%   for this plan, if they apply: a goal they test (the learned test, local, unpredicted),
%   an odd view that does not wrap and whose agent is its centre cell (no `agent`
%   label), a percept of the model's size
view_states(Model, Start, Goal, Ctx) :-
    view_goal(Goal),
    catch(( vocabulary:model_shape(Model, H, W),
            vocabulary:model_vocabulary(Model, V) ), _, fail),
    H mod 2 =:= 1, W mod 2 =:= 1,
    vocab_wraps(V, false),
    vocab_labels(V, Labels),
    \+ memberchk(agent, Labels),
    length(Start, N),
    N >= H * W,
    ensure_view_laws(Model, N, H, W),
    findall(A-Law, view_law_(Model, A, Law), Laws),
    view_context(H, W, Start, Laws, Ctx).

view_goal(learned).
view_goal(local(_, _)).
view_goal(local(_, _, _)).
view_goal(unpredicted).

%   list_step(:Pred, +State, +Action, -Next): option successor(Pred), on lists
list_step(Pred, PT, Action, NT) :-
    PT =.. [p|Percept],
    call(Pred, Percept, Action, Next),
    NT =.. [p|Next].

%   ensure_compiled(+Model, +Percept): the compiled clauses match Model's current trees
%   (tree:model_generation/2 changes whenever they may have changed).
%
%   One clause per action: each cell's tree is specialised to the action (its tests on
%   the action decided now), then cells whose specialised trees differ only in their
%   leaves (one law stated for many cells: its tests are on the same cells, at fixed
%   offsets from the agent) are walked once, the leaf reached giving all their labels
%   in one unification. A leaf copying cell J is the head's J-th argument, so a cell
%   whose tree is a leaf costs nothing at run time: under a turn, a view that turns
%   with the agent is one head unification.
%
%   An action's clause is a function of its specialised trees alone (and N), so it is
%   compiled again only if they changed (compiled_specs/4 holds those it was compiled
%   from): an update mostly rebuilds trees that split on the action first, and changes
%   the branch of the action it observed, so most actions' clauses stay (task 10: three
%   compilations of four avoided). The generation stays the first check, which costs
%   nothing. Where the learner tells which cells' trees changed since the generation
%   compiled last (tree:changed_cells/3: the updates of the paper's order), only those
%   cells are specialised again (changed_specs/6); the others keep their specialised
%   trees (task 8: a few cells of 49 a generation, 539 generations compiled).
ensure_compiled(Model, Percept) :-
    tree:model_generation(Model, Gen),
    length(Percept, N),
    (   compiled_generation(Model, Gen-N)
    ->  true
    ;   (   compiled_generation(Model, Gen0-N),
            tree:changed_cells(Model, Gen0, Cells)
        ->  Changed = cells(Cells)
        ;   Changed = all
        ),
        retractall(compiled_generation(Model, _)),
        model_trees(Model, N, CTs),
        (   catch(model_actions(Model, Actions), _, fail) -> true ; Actions = [] ),
        forall(( compiled_specs(Model, A, _, _), \+ memberchk(A, Actions) ),
               forget_action(Model, A)),
        forall(member(A, Actions), ensure_action(Model, N, CTs, Changed, A)),
        assertz(compiled_generation(Model, Gen-N))
    ).

%   ensure_action(+Model, +N, +CTs, +Changed, +A): Model's clause for action A is that
%   of the trees CTs specialised to A (compiled now unless those of its clause are the
%   same). Changed is cells(Cells), the cells whose trees may differ from those the
%   clause was compiled from, or `all`.
ensure_action(Model, N, CTs, Changed, A) :-
    (   Changed = cells(Cells),
        compiled_specs(Model, A, N, Specs0)
    ->  changed_specs(Cells, N, CTs, A, Specs0, Same),
        (   Same == true
        ->  true
        ;   recompile_action(Model, N, Specs0, A)
        )
    ;   functor(Specs, s, N),
        specialise_cells(1, N, CTs, A, Specs),
        (   compiled_specs(Model, A, N, Specs0),
            Specs0 == Specs
        ->  true
        ;   recompile_action(Model, N, Specs, A)
        )
    ).

recompile_action(Model, N, Specs, A) :-
    forget_action(Model, A),
    compile_action(Model, N, Specs, A),
    assertz(compiled_specs(Model, A, N, Specs)).

%   changed_specs(+Cells, +N, +CTs, +A, !Specs, -Same): the specialised trees of Cells
%   (those up to N) made again from CTs in Specs (the clause's, read from
%   compiled_specs/4: a copy, set in place); Same is `true` if none of them changed.
%   The other cells' trees are those Specs was made from, so it is then what
%   specialise_cells/5 would make.
changed_specs([], _, _, _, _, Same) :-
    (   var(Same) -> Same = true ; true ).
changed_specs([C|Cs], N, CTs, A, Specs, Same) :-
    (   C =< N
    ->  arg(C, CTs, T0),
        (   nonvar(T0) -> specialise(T0, A, T) ; T = none ),
        arg(C, Specs, T1),
        (   T1 == T
        ->  true
        ;   setarg(C, Specs, T),
            Same = false
        )
    ;   true
    ),
    changed_specs(Cs, N, CTs, A, Specs, Same).

forget_action(Model, A) :-
    retractall(compiled_percept(Model, A, _, _)),
    retractall(compiled_specs(Model, A, _, _)).

%   specialise_cells(+C, +N, +CTs, +A, +Specs): argument C.. of Specs the tree of cell
%   C.. specialised to A (`none`: the cell has no tree)
specialise_cells(C, N, CTs, A, Specs) :-
    (   C > N
    ->  true
    ;   arg(C, CTs, T0),
        arg(C, Specs, T),
        (   nonvar(T0) -> specialise(T0, A, T) ; T = none ),
        C1 is C + 1,
        specialise_cells(C1, N, CTs, A, Specs)
    ).

%   ensure_view_laws(+Model, +N, +H, +W): the view laws (plan_view.pl) match Model's
%   current trees: per action, every cell's tree specialised to it, grouped by skeleton
%   as compile_action/4 groups them (a cell whose tree is a leaf, or that has none, in
%   the group of skeleton leaf(0))
ensure_view_laws(Model, N, H, W) :-
    tree:model_generation(Model, Gen),
    (   view_generation(Model, Gen-N)
    ->  true
    ;   retractall(view_law_(Model, _, _)),
        retractall(view_generation(Model, _)),
        model_trees(Model, N, CTs),
        (   catch(model_actions(Model, Actions), _, fail) -> true ; Actions = [] ),
        forall(member(A, Actions),
               ( view_groups(CTs, A, N, Groups),
                 view_law(H, W, N, Groups, Law),
                 assertz(view_law_(Model, A, Law)) )),
        assertz(view_generation(Model, Gen-N))
    ).

view_groups(CTs, A, N, Groups) :-
    numlist(1, N, Cells),
    maplist(view_cell_skeleton(CTs, A), Cells, Keyed0),
    msort(Keyed0, Keyed),
    group_pairs_by_key(Keyed, Groups).

view_cell_skeleton(CTs, A, Cell, Skel-(Cell-Leaves)) :-
    arg(Cell, CTs, T0),
    (   nonvar(T0)
    ->  specialise(T0, A, T),
        (   T = leaf(L)
        ->  Skel = leaf(0), Leaves = [L]
        ;   skeleton(T, Skel, 0, _, Leaves, [])
        )
    ;   Skel = leaf(0), Leaves = [class(unknown)]
    ).

%   compile_action(+Model, +N, +Specs, +A): assert Model's clause for action A from the
%   cells' trees specialised to it (Specs, specialise_cells/5)
compile_action(Model, N, Specs, A) :-
    functor(PT, p, N),
    functor(NT, p, N),
    numlist(1, N, Cells),
    foldl(cell_skeleton(Specs, PT, NT), Cells, [], Keyed0),
    msort(Keyed0, Keyed),
    group_pairs_by_key(Keyed, Groups),
    maplist(group_goal(PT), Groups, Goals),
    list_conj(Goals, Body),
    assertz((compiled_percept(Model, A, PT, NT) :- Body)).

%   model_trees(+Model, +N, -Trees): Model's trees of cells 1..N as trees(T1, ..., TN),
%   a cell without a tree an unbound argument (so that compiling N cells reads each
%   cell's tree in constant time, where a list of pairs was walked for every cell).
%   Read from the learner's array of the current generation (tree:tree_array/3, the
%   first model_tree/3 tree of each cell, as this read before), which copies no tree:
%   a findall/3 of model_tree/3 copied every tree twice, out of the database and out of
%   the bag, at each search of a new generation (task 10: 49,000 trees, about 2% of
%   its trial's CPU).
model_trees(Model, N, Trees) :-
    tree:tree_array(Model, N, Array),
    functor(Trees, trees, N),
    array_trees(1, N, Array, Trees).

array_trees(C, N, Array, Trees) :-
    (   C > N
    ->  true
    ;   arg(C, Array, T),
        (   T == no_tree -> true ; arg(C, Trees, T) ),
        C1 is C + 1,
        array_trees(C1, N, Array, Trees)
    ).

%   cell_skeleton(+Specs, +PT, +Next, +Cell, +Keyed0, -Keyed): Cell's tree specialised
%   to the action (in Specs). A leaf (or no tree) is its label now, in Next; else the
%   tree's skeleton (its leaves numbered) keyed with the cell's output variable and leaf
%   labels.
cell_skeleton(Specs, PT, NT, Cell, K0, K) :-
    arg(Cell, NT, V),
    arg(Cell, Specs, T),
    (   T == none
    ->  V = unknown, K = K0
    ;   T = leaf(L)
    ->  leaf_term(L, PT, V), K = K0
    ;   skeleton(T, Skel, 0, _, Leaves, []),
        K = [Skel-(V-Leaves)|K0]
    ).

leaf_term(class(L), _, L).
leaf_term(copy(J), PT, V) :- arg(J, PT, V).

%   specialise(+Tree, +Action, -Tree1): Tree for Action alone (tests on the action
%   decided; a split whose branches and `other` all became one leaf is that leaf)
specialise(leaf(L), _, leaf(L)).
specialise(split(action, Bs, O), A, T) :-
    (   memberchk(A-S, Bs) -> specialise(S, A, T)
    ;   O == none -> T = leaf(class(unknown))
    ;   specialise(O, A, T)
    ).
specialise(split(cell(J), Bs0, O0), A, T) :-
    maplist(specialise_branch(A), Bs0, Bs),
    (   O0 == none -> O = none ; specialise(O0, A, O) ),
    (   O = leaf(L), forall(member(_-S, Bs), S == leaf(L))
    ->  T = O
    ;   T = split(cell(J), Bs, O)
    ).

specialise_branch(A, V-S0, V-S) :-
    specialise(S0, A, S).

%   skeleton(+Tree, -Skel, +I0, -I, -Leaves, ?Tail): Skel is Tree with its leaves
%   numbered from I0, Leaves their labels in that order
skeleton(leaf(L), leaf(I0), I0, I, [L|T], T) :-
    I is I0 + 1.
skeleton(split(At, Bs0, O0), split(At, Bs, O), I0, I, Ls, T) :-
    foldl(skel_branch, Bs0, Bs, I0-Ls, I1-L1),
    (   O0 == none -> O = none, I = I1, L1 = T
    ;   skeleton(O0, O, I1, I, L1, T)
    ).

skel_branch(V-S0, V-S, I0-L0, I-L) :-
    skeleton(S0, S, I0, I, L0, L).

%   group_goal(+PT, +Skel-Members, -Goal): walk Skel once; at leaf I bind every
%   member's output variable to its I-th leaf label
group_goal(PT, Skel-Members, Goal) :-
    pairs_keys_values(Members, Vs, LeafLists),
    skel_goal(Skel, PT, Vs, LeafLists, Goal).

skel_goal(leaf(I), PT, Vs, LeafLists, Goal) :-
    maplist(nth_leaf_term(I, PT), LeafLists, Ts),
    unify_goal(Vs, Ts, Goal).
skel_goal(split(cell(J), Bs, O), PT, Vs, LLs, Goal) :-
    arg(J, PT, X),
    branches_goal(Bs, O, X, PT, Vs, LLs, Goal).

nth_leaf_term(I, PT, Leaves, V) :-
    nth0(I, Leaves, L),
    leaf_term(L, PT, V).

branches_goal([], none, _, _, Vs, _, Goal) :- !,
    length(Vs, N), length(Us, N), maplist(=(unknown), Us),
    unify_goal(Vs, Us, Goal).
branches_goal([], O, _, PT, Vs, LLs, G) :-
    skel_goal(O, PT, Vs, LLs, G).
branches_goal([Val-Sub|Bs], O, X, PT, Vs, LLs, (X == Val -> G ; Rest)) :-
    skel_goal(Sub, PT, Vs, LLs, G),
    branches_goal(Bs, O, X, PT, Vs, LLs, Rest).

%   unify_goal(+Vs, +Ts, -Goal): V1 = T1, ..., Vn = Tn, one unification a cell, which
%   the clause compiler makes a VM instruction each; `Vs = Ts` on the two lists built
%   both lists at every call and called =/2 on them (task 8: a third of the compiled
%   step's time)
unify_goal(Vs, Ts, Goal) :-
    maplist(eq_goal, Vs, Ts, Eqs),
    list_conj(Eqs, Goal).

eq_goal(V, T, V = T).

list_conj([], true).
list_conj([G], G) :- !.
list_conj([G|Gs], (G, C)) :- list_conj(Gs, C).
