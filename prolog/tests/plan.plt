:- use_module('../plan').
:- use_module('../lead1_api', [new_model/8]).
:- use_module('../experience').

%   A toy model on a 5x5 grid of positions, percept [Row, Col]; a wall at row 2 col 1..3.
toy([R, C], A, [R1, C1]) :-
    move(A, R, C, R2, C2),
    (   R2 >= 0, R2 < 5, C2 >= 0, C2 < 5, \+ wall(R2, C2)
    ->  R1 = R2, C1 = C2
    ;   R1 = R, C1 = C
    ).
move(up, R, C, R1, C) :- R1 is R - 1.
move(down, R, C, R1, C) :- R1 is R + 1.
move(left, R, C, R, C1) :- C1 is C - 1.
move(right, R, C, R, C1) :- C1 is C + 1.
wall(2, C) :- between(0, 3, C).

%   An "invented" model: every prediction is new, as a wrong model's are.
fresh([N], A, [N1]) :-
    nth0(I, [up, down, left, right], A), !,
    N1 is N * 4 + I + 1.

%   A model whose second cell is never predicted (as a cell with no tree's is).
unk([N, _], inc, [N1, unknown]) :-
    N1 is min(N + 1, 3).

%   Invented percepts as big as a wide view's: 5,000 values each.
big([N|_], A, [N1|Pad]) :-
    nth0(I, [up, down, left, right], A), !,
    N1 is N * 4 + I + 1,
    numlist(1, 5000, Pad).

:- begin_tests(plan).

test(shortest_plan) :-
    plan(m, [0, 0], percept([4, 0]), [successor(toy)], R),
    R.status == found,
    length(R.actions, 12),           % around the wall: right*4, down*4, left*4
    foldl([A, P0, P]>>toy(P0, A, P), R.actions, [0, 0], End),
    End == [4, 0].

test(already_adjacent) :-
    plan(m, [0, 0], percept([0, 1]), [successor(toy)], R),
    assertion(R.actions == [right]).

test(unreachable_goal_is_none) :-
    plan(m, [0, 0], percept([2, 0]), [successor(toy)], R),
    assertion(R.status == none),
    assertion(R.actions == []),
    assertion(R.exhausted == true).     % every reachable position searched

test(depth_limit) :-
    plan(m, [0, 0], percept([4, 0]), [successor(toy), depth(5)], R),
    assertion(R.status == none),
    assertion(R.exhausted == false).    % the goal lies beyond the cut

%   a found plan, or a capped search, never says the space was searched whole
test(exhausted_only_for_none) :-
    plan(m, [0, 0], percept([4, 0]), [successor(toy)], R1),
    assertion(R1.exhausted == false),
    plan(m, [0], percept([-1]), [successor(fresh), node_cap(50)], R2),
    assertion(R2.exhausted == false).

test(node_cap_stops_invented_percepts) :-
    plan(m, [0], percept([-1]), [successor(fresh), node_cap(50)], R),
    assertion(R.status == capped),
    assertion(R.nodes == 50).

%   node_cap(auto(K)): K x (D + 1) nodes by the end of depth D. Invented percepts, four
%   a node: depth 0 expands 1 node, depth 1 four (5 <= 6), depth 2 stops at 9.
test(node_cap_grows_with_depth) :-
    plan(m, [0], percept([-1]), [successor(fresh), node_cap(auto(3))], R),
    assertion(R.status == capped),
    assertion(R.nodes == 9).

%   An `unknown` in a cell proved to have no tree (tree:cell_status/3 failed) is no
%   experience to explore for: an exploration goal is not met by it.
test(failed_cells_are_no_exploration_goal,
     [cleanup(retractall(tree:cell_status(mfail, _, _)))]) :-
    plan(mfail, [0, x], unpredicted, [successor(unk), actions([inc])], R0),
    assertion(R0.status == found),
    assertz(tree:cell_status(mfail, 2, failed(3))),
    plan(mfail, [0, x], unpredicted, [successor(unk), actions([inc])], R),
    assertion(R.status == none),
    plan(mfail, [0, x], local([1], []), [successor(unk), actions([inc])], R1),
    assertion(R1.actions == [inc]).     % an action never taken there: still a goal

%   A frontier that outgrows the stack (here a thread's 16 MB, in the agent Prolog's
%   1 GB) within the node cap: the search is given up (status memory), not an error.
test(out_of_stack_is_given_up) :-
    thread_self(Me),
    thread_create(( plan(m, [0], percept([-1]),
                         [successor(big), node_cap(1000000), depth(30)], R),
                    thread_send_message(Me, plan_result(R)) ),
                  Id, [stack_limit(16_000_000)]),
    thread_join(Id, Exit),
    Exit == true,                       % the search's error, unhandled, is the thread's
    thread_get_message(Me, plan_result(R), [timeout(0)]),
    assertion(R.status == memory),
    assertion(R.actions == []).

test(bad_goal, [error(domain_error(plan_goal, foo))]) :-
    plan(m, [0, 0], foo, [successor(toy)], _).

test(depth_reported) :-
    plan(m, [0, 0], percept([1, 1]), [successor(toy)], R),
    assertion(R.depth == 2).

%   A model that knows nothing past column 2: its predictions there are unknown.
partial([R, C], A, Q) :-
    toy([R, C], A, [R1, C1]),
    (   C1 > 2 -> Q = [R1, unknown] ; Q = [R1, C1] ).

test(unknown_percepts_are_dead_ends) :-
    plan(m, [0, 0], percept([4, 0]), [successor(partial)], R),
    assertion(R.status == none).

test(unknown_percepts_kept_on_request) :-
    plan(m, [0, 0], percept([1, 1]), [successor(partial), unknown(keep)], R),
    assertion(R.status == found).

%   Exploration to what the model cannot predict: the nearest percept holding unknown
%   cells, whether it was seen before or not (three steps right reach column 3).
test(unpredicted_is_the_nearest_unknown_outcome) :-
    plan(m, [0, 0], unpredicted, [successor(partial)], R),
    assertion(R.status == found),
    assertion(R.actions == [right, right, right]).

%   A model that predicts x beside the count up to 2, then an unknown cell, and a
%   failure test "no x in view, or a z": the unknown cell equals no label, so the test
%   holds at the target, but not with the cell read as it was before the step (x): the
%   target stays the search's. A state it predicts whole to fail (y where x was) stays
%   a dead end, and so does a target whose known cells fail it (a z).
unk_x([N, _], inc, Q) :-
    (   N < 2 -> N1 is N + 1, Q = [N1, x] ; Q = [3, unknown] ).
unk_y([N, _], inc, Q) :-
    (   N < 1 -> N1 is N + 1, Q = [N1, x] ; N =:= 1 -> Q = [2, y] ; Q = [3, unknown] ).
unk_z([N, _], inc, Q) :-
    (   N < 1 -> N1 is N + 1, Q = [N1, x] ; Q = [z, unknown] ).

fail_no_x(M) :-
    goal:clear_goal(M),
    goal:goal_shape(M, 1, 2),
    goal:set_goal_rule_terms(M, [[none_within(x, 9)], [within(z, 9)]]).

test(unpredicted_target_is_not_judged_by_the_failure_test,
     [cleanup(goal:clear_goal(fx))]) :-
    fail_no_x(fx),
    plan(m, [0, x], unpredicted, [successor(unk_x), actions([inc]), fail(fx)], R),
    assertion(R.status == found),
    assertion(R.actions == [inc, inc, inc]),
    plan(m, [0, x], unpredicted, [successor(unk_y), actions([inc]), fail(fx)], R2),
    assertion(R2.status == none),
    plan(m, [0, x], unpredicted, [successor(unk_z), actions([inc]), fail(fx)], R3),
    assertion(R3.status == none).

%   A cell 2 whose `poke` outcome no experience can predict (a partial cell,
%   action_fallback) and whose `unknown` the next `inc` carries into cell 1, as a turn
%   carries the cell in front to the one beside: [poke, inc] reaches an unknown cell 1,
%   which a search would take for an outcome not yet seen. With cell 2 partial the
%   state after `poke` is no node of an exploration search, and the target is the
%   unknown that four `inc`s reach; with cell 2 failed for every action (its unknown
%   follows every step: left alone), it is [poke, inc].
poke([N, V], A, Q) :-
    (   A == poke -> Q = [N, unknown]
    ;   V == unknown -> Q = [unknown, unknown]
    ;   N < 3 -> N1 is N + 1, Q = [N1, V]
    ;   Q = [unknown, V]
    ).

test(an_unknown_no_experience_can_predict_is_no_exploration_target,
     [cleanup(retractall(tree:cell_status(m, 2, _)))]) :-
    Opts = [successor(poke), actions([poke, inc]), unknown(keep)],
    assertz(tree:cell_status(m, 2, failed(3))),
    plan(m, [0, x], unpredicted, Opts, R0),
    assertion(R0.actions == [poke, inc]),
    retractall(tree:cell_status(m, 2, _)),
    assertz(tree:cell_status(m, 2, partial(3, [poke]))),
    plan(m, [0, x], unpredicted, Opts, R),
    assertion(R.status == found),
    assertion(R.actions == [inc, inc, inc, inc]),
    plan(m, [0, x], local([2], []), Opts, RL),
    assertion(RL.actions == [poke]).           % never tried there: tried, whatever it does

test(unpredicted_none_where_the_model_predicts_everything) :-
    plan(m, [0, 0], unpredicted, [successor(toy)], R),
    assertion(R.status == none).

%   Local novelty: the nearest action never taken in a neighbourhood (here the column,
%   cell 2), blocked or not: `up` was taken everywhere in row 0 but `right` only in
%   columns 0..2, so the plan goes right to column 3 and then tries `right` there.
test(local_is_the_nearest_untried_action) :-
    numlist(0, 4, Cols),
    findall(Try, ( member(C, Cols), member(A, [up, down, left]), Try = [A, C] ), T0),
    findall([right, C], between(0, 2, C), T1),
    append(T0, T1, Tried),
    plan(m, [0, 0], local([2], Tried), [successor(toy)], R),
    assertion(R.status == found),
    assertion(R.actions == [right, right, right, right]).

test(local_tries_an_action_predicted_blocked) :-
    % at [0, 0] every action was tried but `up` (blocked by the border): it is the plan
    findall([A, 0], member(A, [down, left, right]), T0),
    findall([A, C], ( between(1, 4, C), member(A, [up, down, left, right]) ), T1),
    append(T0, T1, Tried),
    plan(m, [0, 0], local([2], Tried), [successor(toy)], R),
    assertion(R.actions == [up]).

test(local_none_where_every_action_was_tried) :-
    findall([A, C], ( between(0, 4, C), member(A, [up, down, left, right]) ), Tried),
    plan(m, [0, 0], local([2], Tried), [successor(toy)], R),
    assertion(R.status == none).

%   The states met are kept by term_hash/2: two states of one hash (found here by
%   search: hashes have 24 bits, so a few thousand terms hold a collision) are still
%   two states, each met once, each with its own value.
colliding(A, B) :-
    findall(H-s(I, x), ( between(1, 50000, I), term_hash(s(I, x), H) ), HTs0),
    keysort(HTs0, HTs),
    append(_, [H-A, H-B|_], HTs), !.

test(seen_states_by_hash_with_collisions) :-
    colliding(A, B),
    assertion(A \== B),
    term_hash(A, HA), term_hash(B, HB), assertion(HA == HB),
    plan:seen_new(S),
    assertion(plan:seen_add(S, A)),
    assertion(\+ plan:seen_get(S, B, _)),
    assertion(plan:seen_add(S, B)),
    assertion(\+ plan:seen_add(S, A)),
    assertion(\+ plan:seen_add(S, B)),
    plan:seen_put(S, B, 7),
    plan:seen_put(S, A, 3),
    assertion(plan:seen_get(S, A, 3)),
    assertion(plan:seen_get(S, B, 7)),
    assertion(\+ plan:seen_get(S, s(0, y), _)),
    plan:seen_destroy(S).

%   seen_relax/3, a best-first search's one lookup per successor: a state new or met
%   by a longer way is taken and recorded, one met by a way as short or shorter is
%   refused; colliding states keep their own values, and an unread form counts states
%   that differ only in an unread attribute as one.
test(seen_relax_keeps_the_shortest_way_to_each_state) :-
    colliding(A, B),
    plan:seen_new(S),
    assertion(plan:seen_relax(S, A, 5)),
    assertion(\+ plan:seen_relax(S, A, 5)),
    assertion(\+ plan:seen_relax(S, A, 6)),
    assertion(plan:seen_relax(S, B, 9)),          % B's hash is A's: B still new
    assertion(plan:seen_relax(S, A, 2)),
    assertion(plan:seen_get(S, A, 2)),
    assertion(plan:seen_relax(S, B, 4)),
    assertion(plan:seen_get(S, B, 4)),
    assertion(\+ plan:seen_relax(S, B, 4)),
    plan:seen_destroy(S),
    plan:seen_new(unread([3]), U),
    assertion(plan:seen_relax(U, p(a, b, left), 3)),
    assertion(\+ plan:seen_relax(U, p(a, b, right), 3)),
    assertion(plan:seen_relax(U, p(a, b, right), 1)),
    assertion(plan:seen_get(U, p(a, b, toggle), 1)),
    plan:seen_destroy(U).

%   The distance bound's table: every cell's distance from the agent.
test(distances_of_every_cell) :-
    plan:distances(3, 5, 7, Dists),         % 3 x 5 view, agent at row 1 col 2 (0-based)
    assertion(Dists == d(3, 2, 1, 2, 3, 2, 1, 0, 1, 2, 3, 2, 1, 2, 3)).

%   The bound itself: the nearest goal or unknown cell, |distance - D| for near/2.
test(distance_bound_reads_the_nearest_label) :-
    plan:distances(3, 5, 7, Dists),
    Spec = spec([[lit(g, near, 0, 0)]], 3, 5, 7-Dists, whole),
    plan:h_value(Spec, p(e, e, e, e, g,  e, e, e, e, e,  e, e, e, e, e), H1),
    assertion(H1 == 3),
    plan:h_value(Spec, p(e, e, e, e, g,  e, e, e, unknown, e,  e, e, e, e, e), H2),
    assertion(H2 == 1),
    plan:h_value(Spec, p(e, e, e, e, e,  e, e, e, e, e,  e, e, e, e, e), H3),
    assertion(H3 == 0).

%   A label no cell holds and no leaf predicts: no goal of that term (never); a second
%   term still bounds the state, an unknown cell may be the label, and so may an
%   attribute's (what the agent carries).
test(distance_bound_never_where_the_label_cannot_appear) :-
    plan:distances(3, 5, 7, Dists),
    Empty = p(e, e, e, e, e,  e, e, e, e, e,  e, e, e, e, e),
    plan:h_value(spec([[lit(g, near, 0, never)]], 3, 5, 7-Dists, whole), Empty, H1),
    assertion(H1 == never),
    plan:h_value(spec([[lit(g, near, 0, never)], [lit(e, near, 1, never)]], 3, 5,
                      7-Dists, whole), Empty, H2),
    assertion(H2 == 1),                     % e on the agent's own cell: one step away
    plan:h_value(spec([[lit(g, near, 0, never)]], 3, 5, 7-Dists, whole),
                 p(e, e, e, e, e,  e, e, e, unknown, e,  e, e, e, e, e), H3),
    assertion(H3 == 1),
    plan:h_value(spec([[lit(g, near, 0, never)]], 3, 5, 7-Dists, whole),
                 p(e, e, e, e, e,  e, e, e, e, e,  e, e, e, e, e,  g), H4),
    assertion(H4 == 0).                     % carried (an attribute): a drop may place it

%   A 3x3 model of hand-made trees for the compiled and walked successors: cell 1 moves
%   under `up` and `down`, cell 5 reads cell 2, the rest keep their label; cell 9 has no
%   tree.
walk_model(M, Up) :-
    vocabulary:paper_vocabulary(3, 3, V),
    vocabulary:set_model_vocabulary(M, V),
    findall(C-leaf(copy(C)), between(2, 4, C), Keep1),
    findall(C-leaf(copy(C)), between(6, 8, C), Keep2),
    T1 = split(action, [up-Up, down-leaf(class(rock))], leaf(copy(1))),
    T5 = split(cell(2), [sand-leaf(class(tree)), rock-leaf(copy(4))], none),
    append([[1-T1], Keep1, [5-T5], Keep2], Pairs),
    tree:set_model_trees(M, Pairs).

walk_percepts([[sand, sand, ground, rock, ground, flower, wall, water, tree],
               [rock, rock, tree, sand, sand, ground, ground, ground, ground],
               [tree, ground, sand, flower, rock, rock, sand, water, wall]]).

%   The walk of a search's first predictions (lazy_step/7) is the compiled clauses'
%   prediction and tree:predict_percept/4's, for every action and percept.
test(walked_successor_is_the_compiled_one) :-
    walk_model(wm1, leaf(copy(2))),
    plan:model_trees(wm1, 9, CTs),
    walk_percepts(Ps),
    forall(( member(P, Ps), member(A, [up, down, left, right]) ),
           ( PT =.. [p|P],
             functor(NT, p, 9),
             plan:walk_cells(1, 9, CTs, PT, A, NT),
             NT =.. [p|Walked],
             plan:compiled_predict(wm1, P, A, Compiled),
             tree:predict_percept(wm1, P, A, Trees),
             assertion(Walked == Compiled),
             assertion(Walked == Trees) )).

%   A search of a few predictions leaves the trees uncompiled; one that makes more than
%   interpret_limit/1 compiles them at that prediction and goes on through the clauses,
%   with the same successors.
test(search_compiles_after_its_walks) :-
    walk_model(wm2, leaf(copy(2))),
    walk_percepts([P|_]),
    tree:model_generation(wm2, Gen),
    plan(wm2, P, percept([x]), [depth(1)], R),
    assertion(R.status == none),
    assertion(\+ plan:compiled_generation(wm2, Gen-9)),
    plan:whole_step(wm2, P, Step),
    Step = lazy_step(_, _, _, Left),
    nb_setarg(1, Left, 1),
    PT =.. [p|P],
    call(plan:Step, PT, up, N1),
    assertion(\+ plan:compiled_generation(wm2, Gen-9)),
    call(plan:Step, PT, up, N2),
    assertion(plan:compiled_generation(wm2, Gen-9)),
    assertion(Left == left(compiled)),
    call(plan:Step, PT, down, N3),
    tree:predict_percept(wm2, P, up, U), UT =.. [p|U],
    tree:predict_percept(wm2, P, down, D), DT =.. [p|D],
    assertion(N1 == UT), assertion(N2 == UT), assertion(N3 == DT),
    plan:whole_step(wm2, P, Step2),
    assertion(Step2 == compiled_step(wm2)).

%   Trees that changed for one action recompile that action's clause only (the others'
%   clauses are the same clauses), and the predictions follow the new trees.
test(only_changed_actions_recompile) :-
    walk_model(wm3, leaf(copy(2))),
    walk_percepts([P|_]),
    plan:ensure_compiled(wm3, P),
    findall(A-Ref, clause(plan:compiled_percept(wm3, A, _, _), _, Ref), Refs0),
    length(Refs0, 4),
    walk_model(wm3, leaf(class(water))),       % cell 1 under `up` changed
    plan:ensure_compiled(wm3, P),
    findall(A-Ref, clause(plan:compiled_percept(wm3, A, _, _), _, Ref), Refs1),
    length(Refs1, 4),
    forall(member(A, [down, left, right]),
           ( memberchk(A-R0, Refs0), memberchk(A-R1, Refs1), assertion(R0 == R1) )),
    memberchk(up-U0, Refs0), memberchk(up-U1, Refs1),
    assertion(U0 \== U1),
    forall(member(A, [up, down, left, right]),
           ( plan:compiled_predict(wm3, P, A, C),
             tree:predict_percept(wm3, P, A, T),
             assertion(C == T) )),
    plan:compiled_predict(wm3, P, up, [water|_]).

%   A new generation of trees is compiled at once after one whose searches made more
%   than interpret_limit/1 predictions, walked after one that made fewer; a search's
%   nodes times its actions are added to its generation's use.
test(heavy_generation_compiles_the_next_at_once) :-
    walk_model(wm4, leaf(copy(2))),
    walk_percepts([P|_]),
    plan:interpret_limit(Limit),
    Heavy is Limit + 1,
    retractall(plan:plan_use(wm4, _, _)),
    assertz(plan:plan_use(wm4, old-9, Heavy)),
    tree:model_generation(wm4, Gen),
    plan:whole_step(wm4, P, Step),
    assertion(Step == compiled_step(wm4)),
    assertion(plan:compiled_generation(wm4, Gen-9)),
    walk_model(wm4, leaf(class(water))),        % a new generation, after a light one
    retractall(plan:plan_use(wm4, _, _)),
    assertz(plan:plan_use(wm4, old-9, 3)),
    plan:whole_step(wm4, P, Step2),
    assertion(Step2 = lazy_step(wm4, _, _, left(Limit))),
    plan(wm4, P, percept([x]), [depth(1)], R),
    tree:model_generation(wm4, Gen2),
    Used is R.nodes * 4,
    assertion(plan:plan_use(wm4, Gen2-9, Used)).

:- end_tests(plan).

%   A corridor of four floor cells seen in an egocentric window of 7 cells (the agent's
%   cell 4, the one ahead 5; `o` beyond the corridor), then the attribute carrying
%   (cell 8, k or nothing). The agent faces right: `right` and `left` move it onto
%   floor (`e`) only; `drop` puts the key it carries on the floor ahead, `drop_back` on
%   the floor behind; `pick` takes up the key ahead.
corridor(P, right, N) :- !,
    (   nth1(5, P, e) -> shifted(P, 1, N) ; N = P ).
corridor(P, left, N) :- !,
    (   nth1(3, P, e) -> shifted(P, -1, N) ; N = P ).
corridor(P, drop, N) :- !,
    (   nth1(8, P, k), nth1(5, P, e) -> put([5-k, 8-nothing], P, N) ; N = P ).
corridor(P, drop_back, N) :- !,
    (   nth1(8, P, k), nth1(3, P, e) -> put([3-k, 8-nothing], P, N) ; N = P ).
corridor(P, pick, N) :-
    (   nth1(8, P, nothing), nth1(5, P, k) -> put([5-e, 8-k], P, N) ; N = P ).

%   the window moved by D cells (the corridor stays, so its cells shift by -D)
shifted(P, D, N) :-
    length(G0, 7), append(G0, [C], P),
    findall(V, ( between(1, 7, J), J1 is J + D,
                 ( nth1(J1, G0, V0) -> V = V0 ; V = o ) ),
            G),
    append(G, [C], N).

put([], P, P).
put([I-V|T], P0, P) :-
    nth1(I, P0, _, Rest), nth1(I, P1, V, Rest),
    put(T, P1, P).

corridor_model(M) :-
    clear_experience(M),
    new_model(M, 1, 7, [right, left, drop, drop_back, pick],
                        [e, k, o, nothing], [carrying], @(false), _{}),
    % one stored step: the key put down ahead, on the floor
    add_transition(M, [o, o, o, e, e, e, e, k], drop,
                              [o, o, o, e, k, e, e, nothing], _).

%   every neighbourhood key [Action, AgentCell, Ahead, Carrying] tried but Untried
tried_but(Untried, Keys) :-
    findall([A, C, F, K],
            ( member(A, [right, left, drop, drop_back, pick]),
              member(C, [e, k, o]), member(F, [e, k, o]), member(K, [k, nothing]),
              [A, C, F, K] \== Untried ),
            Keys).

:- begin_tests(merged_states, [setup(corridor_model(mc)),
                               cleanup(clear_experience(mc))]).

test(merged_search_finds_a_plan_in_fewer_nodes) :-
    % the goal: `right` at the corridor's end (ahead `o`) with nothing carried; the key
    % must be put down somewhere first, and where it lies multiplies the states
    tried_but([right, e, o, nothing], Tried),
    Start = [o, o, o, e, e, e, e, k],
    Opts = [successor(corridor), depth(20), node_cap(10000)],
    plan(mc, Start, local([4, 5, 8], Tried), Opts, R0),
    plan(mc, Start, local([4, 5, 8], Tried), [merge_movable(always)|Opts], R1),
    assertion(R0.status == found),
    assertion(R1.status == found),
    assertion(R1.nodes < R0.nodes),
    foldl([A, P0, P]>>corridor(P0, A, P), R1.actions, Start, _),
    once(append(Before, [right], R1.actions)),      % it ends with the untried action
    foldl([A, P0, P]>>corridor(P0, A, P), Before, Start, End),
    nth1(5, End, o), nth1(8, End, nothing).

test(merged_search_that_finds_none_is_not_exhausted) :-
    tried_but(none, Tried),
    Start = [o, o, o, e, e, e, e, k],
    Opts = [successor(corridor), depth(20), node_cap(10000)],
    plan(mc, Start, local([4, 5, 8], Tried), Opts, R0),
    plan(mc, Start, local([4, 5, 8], Tried), [merge_movable(always)|Opts], R1),
    assertion(R0.status == none), assertion(R0.exhausted == true),
    assertion(R1.status == none), assertion(R1.exhausted == false).

test(on_cap_merges_only_where_the_cap_stopped_the_search) :-
    tried_but([right, e, o, nothing], Tried),
    Start = [o, o, o, e, e, e, e, k],
    Opts = [successor(corridor), depth(20), merge_movable(on_cap)],
    plan(mc, Start, local([4, 5, 8], Tried), [node_cap(10000)|Opts], R0),
    plan(mc, Start, local([4, 5, 8], Tried), [node_cap(10000), merge_movable(none)|Opts],
         R00),
    assertion(R0.merged == false),
    assertion(R0.actions == R00.actions), assertion(R0.nodes == R00.nodes),
    plan(mc, Start, local([4, 5, 8], Tried), [node_cap(5000), merge_movable(always)|Opts],
         RM),
    Cap = RM.nodes,                  % room for the merged search, not for the whole one
    assertion(R0.nodes > Cap),
    plan(mc, Start, local([4, 5, 8], Tried), [node_cap(Cap)|Opts], R1),
    assertion(R1.status == found), assertion(R1.merged == true),
    assertion(R1.actions == RM.actions),
    assertion(R1.nodes =:= Cap + RM.nodes).

test(an_object_reads_as_the_class_of_the_floor_it_lies_on,
     [cleanup(clear_experience(mb))]) :-
    % a box toggled away leaves the floor (b to e in place: e reads as b's class), and
    % the key put down on the floor: where it lies must read as the floor around it
    clear_experience(mb),
    new_model(mb, 1, 7, [right, left, drop, toggle], [b, e, k, o, nothing], [carrying],
              @(false), _{}),
    add_transition(mb, [o, o, o, e, e, e, e, k], drop, [o, o, o, e, k, e, e, nothing], _),
    add_transition(mb, [o, o, o, e, b, e, e, nothing], toggle,
                       [o, o, o, e, e, e, e, nothing], _),
    Start = p(o, o, o, e, e, e, e, k),
    plan:merge_mask(local([4, 5, 8], []), whole, bfs, mb-none, Start, Mask),
    assertion(Mask = mask(7, [4, 5, 8], [k], b, [b-b, e-b], [])),
    plan:merged_state(Mask, p(e, k, o, e, e, e, e, nothing), F1, D1),
    plan:merged_state(Mask, p(k, e, o, e, e, e, e, nothing), F2, D2),
    assertion(F1 == F2),
    % what merging changed tells the two states apart: the key at cell 2 or at 1 (and
    % the floor cells read as their class)
    assertion(msort(D1, [1-e, 2-k, 6-e, 7-e])),
    assertion(msort(D2, [1-k, 2-e, 6-e, 7-e])).

test(nothing_merged_before_an_object_was_moved, [cleanup(corridor_model(mc))]) :-
    clear_experience(mc),
    tried_but(none, Tried),
    plan(mc, [o, o, o, e, e, e, e, k], local([4, 5, 8], Tried),
         [successor(corridor), depth(20), merge_movable(always)], R),
    assertion(R.exhausted == true).

:- end_tests(merged_states).

%   A corridor with doors seen in an egocentric window of 7 cells (the agent's cell 4,
%   the one ahead 5), then the attribute last (the last action). `toggle` opens (c to
%   d) or closes the door ahead and changes no other cell; `right` and `left` move the
%   agent onto floor (e) or an open door (d).
doors(P, A, N) :-
    doors_grid(P, A, N0),
    put([8-A], N0, N).

doors_grid(P, toggle, N) :- !,
    (   nth1(5, P, c) -> put([5-d], P, N)
    ;   nth1(5, P, d) -> put([5-c], P, N)
    ;   N = P
    ).
doors_grid(P, right, N) :- !,
    (   nth1(5, P, L), memberchk(L, [e, d]) -> shifted(P, 1, N) ; N = P ).
doors_grid(P, left, N) :-
    (   nth1(3, P, L), memberchk(L, [e, d]) -> shifted(P, -1, N) ; N = P ).

doors_model(M) :-
    clear_experience(M),
    new_model(M, 1, 7, [right, left, toggle], [c, d, e, o, none, right, left, toggle],
              [last], @(false), _{}),
    % two stored steps: a door opened in place, and a move (every cell shifts)
    add_transition(M, [e, c, e, e, c, e, c, none], toggle,
                      [e, c, e, e, d, e, c, toggle], _),
    add_transition(M, [e, c, e, e, d, e, c, toggle], right,
                      [c, e, e, d, e, c, o, right], _).

%   every neighbourhood key [Action, AgentCell, Ahead] tried but Untried
doors_tried_but(Untried, Keys) :-
    findall([A, C, F],
            ( member(A, [right, left, toggle]),
              member(C, [c, d, e, o]), member(F, [c, d, e, o]),
              [A, C, F] \== Untried ),
            Keys).

:- begin_tests(merged_in_place, [setup(doors_model(md)),
                                 cleanup(clear_experience(md))]).

test(labels_changed_in_place_read_alike_and_free_attributes_as_one) :-
    Start = p(e, c, e, e, c, e, c, none),
    plan:merge_mask(local([4, 5], []), whole, bfs, md-none, Start, Mask),
    % the toggle joined c and d; the move, which changed many cells, joined nothing
    assertion(Mask = mask(7, [4, 5], [], _, [c-c, d-c], [8])),
    plan:merged_state(Mask, p(d, c, e, d, d, e, d, right), F, Diff),
    % outside the kept cells 4 and 5 an open door reads closed; the attribute as one
    assertion(F == p(c, c, e, d, d, e, c, -)),
    % and the state is its merged form with what merging changed put back
    assertion(msort(Diff, [1-d, 7-d, 8-right])).

test(merged_search_over_doors_finds_the_plan_in_fewer_nodes) :-
    % the untried action: `right` on the open far door, the corridor's end ahead;
    % the doors behind, open or closed, and the last action multiply the states
    doors_tried_but([right, d, o], Tried),
    Start = [e, c, e, e, c, e, c, none],
    Opts = [successor(doors), depth(20), node_cap(10000)],
    plan(md, Start, local([4, 5], Tried), Opts, R0),
    plan(md, Start, local([4, 5], Tried), [merge_movable(always)|Opts], R1),
    assertion(R0.status == found), assertion(R1.status == found),
    assertion(R1.nodes < R0.nodes),
    once(append(Before, [right], R1.actions)),
    foldl([A, P0, P]>>doors(P0, A, P), Before, Start, End),
    nth1(4, End, d), nth1(5, End, o).

test(an_attribute_the_failure_test_reads_is_not_merged,
     [cleanup(goal:clear_goal(fd))]) :-
    goal:clear_goal(fd),
    goal:goal_shape(fd, 1, 7),
    goal:set_goal_rule_terms(fd, [[attr(last, toggle)]]),
    Start = p(e, c, e, e, c, e, c, none),
    plan:merge_mask(local([4, 5], []), whole, bfs, md-fd, Start, Mask),
    assertion(Mask = mask(7, [4, 5], [], _, [c-c, d-c], [])).

test(a_goal_search_counts_states_differing_in_unread_attributes_once,
     [cleanup(goal:clear_goal(md))]) :-
    % the goal: the corridor's end ahead; the last action (cell 8) nothing reads
    goal:clear_goal(md),
    goal:goal_shape(md, 1, 7),
    goal:set_goal_rule_terms(md, [[at(0, 1, o)]]),
    Start = [e, c, e, e, c, e, c, none],
    Opts = [successor(doors), depth(20), node_cap(10000)],
    plan(md, Start, learned, Opts, R0),
    plan(md, Start, learned, [merge_unread(true)|Opts], R1),
    assertion(R0.status == found), assertion(R1.status == found),
    length(R0.actions, L), assertion(length(R1.actions, L)),
    assertion(R1.nodes < R0.nodes),
    assertion(R1.merged == false),
    % a goal test that names the attribute keeps every state
    goal:set_goal_rule_terms(md, [[at(0, 1, o), attr(last, right)]]),
    plan(md, Start, learned, Opts, R2),
    plan(md, Start, learned, [merge_unread(true)|Opts], R3),
    assertion(R3.nodes == R2.nodes), assertion(R3.actions == R2.actions).

test(an_attribute_a_law_reads_is_not_merged,
     [cleanup(tree:set_model_trees(md, []))]) :-
    % the cell ahead's law reads the last action: states that differ there differ
    tree:set_model_trees(md, [5-split(cell(8), [toggle-leaf(class(d))], leaf(copy(5)))]),
    Start = p(e, c, e, e, c, e, c, none),
    plan:merge_mask(local([4, 5], []), whole, bfs, md-none, Start, Mask),
    assertion(Mask = mask(7, [4, 5], [], _, [c-c, d-c], [])).

:- end_tests(merged_in_place).

%   A mission model: a 1 x 3 window (the cell beside the agent 1, the agent's cell 2,
%   the one ahead 3), then the attributes carrying and the mission's colour and type;
%   `still` changes nothing
mission_key_model(M) :-
    new_model(M, 1, 3, [done, left],
              [e, o, door_red_closed, door_blue_closed, nothing, red, blue, green, door],
              [carrying, mission_colour, mission_type], @(false), _{}).

still(P, _, P).

:- begin_tests(mission_keys, [setup(mission_key_model(mk)),
                              cleanup(clear_experience(mk))]).

test(the_slots_read_as_the_objects_each_value_holds) :-
    goal:mission_key_spec(mk, [2, 3, 4, 5, 6], [], Spec),
    goal:mission_key(Spec, [e, door_red_closed, nothing, red, door], K1),
    assertion(K1 == [e, door_red_closed, nothing, [], [1], [], []]),
    goal:mission_key(Spec, [e, door_red_closed, nothing, blue, door], K2),
    assertion(K2 == [e, door_red_closed, nothing, [], [], [], []]).

test(the_ring_reads_as_the_objects_it_holds_not_its_labels) :-
    goal:mission_key_spec(mk, [2, 3, 4, 5, 6, 1], [1], Spec),
    goal:mission_key(Spec, [e, o, nothing, red, door, door_red_closed], K1),
    assertion(K1 == [e, o, nothing, [], [], [], [1]]),
    goal:mission_key(Spec, [e, o, nothing, blue, door, door_blue_closed], K2),
    assertion(K2 == K1),
    goal:mission_key(Spec, [e, o, nothing, blue, door, door_red_closed], K3),
    assertion(K3 == [e, o, nothing, [], [], [], []]).

test(no_slots_among_the_cells_no_spec, [fail]) :-
    goal:mission_key_spec(mk, [2, 3, 4], [], _).

test(an_action_tried_under_one_mission_is_tried_under_another_alike) :-
    % `done` and `left` tried facing the blue door under "the red door"; now under "the
    % green door": by the slots' words both are new, by what the mission relates not
    Tried = [[done, e, door_blue_closed, nothing, red, door],
             [left, e, door_blue_closed, nothing, red, door],
             [left, e, door_blue_closed, nothing, green, door]],  % one key, read alike
    Start = [o, e, door_blue_closed, nothing, green, door],
    plan(mk, Start, local([2, 3, 4, 5, 6], Tried), [successor(still)], R0),
    assertion(R0.actions == [done]),
    plan(mk, Start, local(related([2, 3, 4, 5, 6], []), Tried), [successor(still)], R1),
    assertion(R1.status == none),
    % under "the blue door" the door ahead is the mission's: new by either reading
    Blue = [o, e, door_blue_closed, nothing, blue, door],
    plan(mk, Blue, local(related([2, 3, 4, 5, 6], []), Tried), [successor(still)], R2),
    assertion(R2.actions == [done]).

:- end_tests(mission_keys).
