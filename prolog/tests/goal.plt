/*  plunit tests of the goal module: features, induction, refinement, the rule as terms.
    (Its model-file clauses are tested in rules.plt.)
    Run: swipl -g run_tests -t halt prolog/tests/goal.plt
*/
:- use_module(library(plunit)).
:- use_module(library(lists)).
:- use_module('../goal').
:- use_module('../label_features').

% a 3x3 egocentric percept: all ground but the given (Cell-Label) cells (1-based)
view3(Cells, P) :-
    length(P, 9),
    foldl(put_cell(Cells), P, 1, _).
put_cell(Cells, L, I, I1) :-
    ( memberchk(I-L0, Cells) -> L = L0 ; L = ground ),
    I1 is I + 1.

fresh(M) :-
    clear_goal(M),
    goal_shape(M, 3, 3).

add_all(M, Pairs) :-
    forall(member(Cells-R, Pairs), ( view3(Cells, P), add_goal_pair(M, P, R, _) )).

rule_text(M, T) :-
    induce_goal(M, true),
    goal_rule(M, T).

:- begin_tests(goal_features).

test(egocentric_3x3) :-
    fresh(f),
    view3([2-tree, 9-rock], P),
    goal_features(f, P, Fs),
    assertion(memberchk(at(-1, 0, tree), Fs)),
    assertion(memberchk(at(1, 1, rock), Fs)),
    assertion(memberchk(near(tree, 1), Fs)),
    assertion(memberchk(near(rock, 2), Fs)),
    assertion(memberchk(near(ground, 0), Fs)),
    assertion(memberchk(within(tree, 2), Fs)),
    assertion(\+ memberchk(within(rock, 1), Fs)),
    assertion(\+ memberchk(near(tree, 2), Fs)),
    % one at/3 per cell, the distance features first
    aggregate_all(count, member(at(_, _, _), Fs), 9),
    Fs = [near(ground, 0)|_],
    last(Fs, at(1, 1, rock)).

test(exact_feature_set) :-
    fresh(f),
    view3([2-tree], P),
    goal_features(f, P, Fs),
    assertion(Fs == [near(ground,0), within(ground,0), near(ground,1), near(tree,1),
                     within(ground,1), within(tree,1), near(ground,2), within(ground,2),
                     within(tree,2), at(0,0,ground), at(-1,0,tree), at(0,-1,ground),
                     at(0,1,ground), at(1,0,ground), at(-1,-1,ground), at(-1,1,ground),
                     at(1,-1,ground), at(1,1,ground)]).

test(torus_distance_allocentric) :-
    % 5x5 allocentric view, agent in the corner (0,0): the cell at (4,0) is right above
    % it on the torus, (2,2) is the farthest
    clear_goal(a), goal_shape(a, 5, 5),
    length(P, 25),
    foldl([L, I, I1]>>( ( I =:= 0 -> L = agent ; I =:= 20 -> L = tree
                        ; I =:= 12 -> L = rock ; L = ground ), I1 is I + 1 ), P, 0, _),
    goal_features(a, P, Fs),
    assertion(memberchk(at(-1, 0, tree), Fs)),
    assertion(memberchk(near(tree, 1), Fs)),
    assertion(memberchk(at(2, 2, rock), Fs)),
    assertion(memberchk(near(rock, 4), Fs)),
    assertion(memberchk(near(agent, 0), Fs)).

test(duplicates_once) :-
    fresh(d),
    view3([2-tree], P),
    add_goal_pair(d, P, 1, N1),
    add_goal_pair(d, P, 1, N2),
    goal_pair_count(d, Pos, Neg),
    assertion(N1 == true), assertion(N2 == false),
    assertion(Pos-Neg == 1-0).

test(contradiction) :-
    % one message, in labels: the rewards, what the test reads, the agent's surroundings
    fresh(c),
    view3([2-tree], P),
    add_goal_pair(c, P, 1, _),
    catch(add_goal_pair(c, P, 0, _), error(lead1_reward_contradiction(Msg), _), true),
    assertion(string(Msg)),
    assertion(sub_string(Msg, _, _, _, "reward 1 before is given reward 0 now")),
    assertion(sub_string(Msg, _, _, _, "its 9 grid cells")),
    assertion(sub_string(Msg, _, _, _, "the cell above it tree")),
    goal_pair_count(c, 1, 0).

test(contradiction_names_unread_attributes) :-
    % a model with an attribute the (grid-only) test does not read: the message names
    % how the two percepts differ there
    clear_goal(ca),
    vocabulary:paper_vocabulary(3, 3, V0),
    vocabulary:set_attributes_of_vocab([carrying], V0, V),
    vocabulary:set_model_vocabulary(ca, V),
    view3([2-tree], G),
    append(G, [key], P1), append(G, [nothing], P2),
    add_goal_pair(ca, P1, 1, _),
    catch(add_goal_pair(ca, P2, 0, _), error(lead1_reward_contradiction(Msg), _), true),
    assertion(sub_string(Msg, _, _, _, "carrying: key then nothing")).

test(wrong_length, [error(domain_error(percept_length(9), 3))]) :-
    fresh(w),
    add_goal_pair(w, [ground, tree, ground], 1, _).

test(bad_reward, [error(domain_error(reward, 2))]) :-
    fresh(w),
    view3([], P),
    add_goal_pair(w, P, 2, _).

test(no_shape, [error(existence_error(goal_shape, no_such_model_shape))]) :-
    view3([], P),
    add_goal_pair(no_such_model_shape, P, 1, _).

:- end_tests(goal_features).

:- begin_tests(goal_induction).

test(no_positive_no_test) :-
    fresh(n),
    add_all(n, [[]-0, [9-rock]-0]),
    induce_goal(n, Found),
    assertion(Found == false),
    view3([], P),
    assertion(\+ goal_holds(n, P)),
    assertion(\+ goal_rule(n, _)),
    goal_rule_terms(n, Terms),
    assertion(Terms == none).

test(no_negative_everything) :-
    fresh(e),
    add_all(e, [[2-tree]-1]),
    rule_text(e, T),
    assertion(T == "goal(_)."),
    view3([9-water], Q),
    assertion(goal_holds(e, Q)).

test(next_to_tree_prefers_near_over_at) :-
    % the one positive has a tree above: at(-1,0,tree) is just as consistent, near wins
    fresh(t),
    add_all(t, [[2-tree]-1, []-0, [1-tree]-0, [9-rock]-0, [5-sand]-0]),
    rule_text(t, T),
    assertion(T == "goal(P) :- near(P, tree, 1).").

test(shortest_conjunction) :-
    % goal: next to a tree while standing on sand; neither literal alone is consistent
    fresh(s),
    add_all(s, [[2-tree, 5-sand]-1, [4-tree, 5-sand]-1,
                [2-tree]-0, [5-sand]-0, [5-sand, 1-tree]-0, [6-tree]-0]),
    rule_text(s, T),
    assertion(T == "goal(P) :- near(P, sand, 0), near(P, tree, 1).").

test(negated_feature) :-
    % goal: no rock anywhere near
    fresh(r),
    add_all(r, [[]-1, [1-tree]-1, [8-flower]-1, [2-rock]-0, [9-rock]-0, [5-rock]-0]),
    rule_text(r, T),
    assertion(T == "goal(P) :- none_within(P, rock, 2).").

test(disjunction_when_no_conjunction) :-
    fresh(o),
    add_all(o, [[2-tree]-1, [4-water]-1, [8-tree]-1, [6-water]-1,
                []-0, [1-tree]-0, [9-water]-0, [3-rock]-0, [2-rock]-0]),
    induce_goal(o, [max_literals(1)], true),
    goal_rule(o, T),
    assertion(T == "goal(P) :- near(P, tree, 1).\ngoal(P) :- near(P, water, 1).").

test(consistent_with_every_pair) :-
    fresh(k),
    Pairs = [[2-tree]-1, [4-water, 1-rock]-1, [8-tree, 5-sand]-1, [6-flower]-0,
             []-0, [1-tree]-0, [9-water]-0, [3-rock]-0, [2-rock, 4-tree]-1,
             [2-sand, 3-sand]-0, [7-water, 8-water]-1],
    add_all(k, Pairs),
    induce_goal(k, true),
    forall(member(Cells-R, Pairs),
           ( view3(Cells, P),
             ( goal_holds(k, P) -> R1 = 1 ; R1 = 0 ),
             assertion(R1 == R) )).

test(refinement_after_false_positive) :-
    % positives next to both a flower and a tree: near(flower, 1) is learned first
    fresh(x),
    add_all(x, [[2-tree, 4-flower]-1, [8-tree, 6-flower]-1, []-0, [1-tree, 3-flower]-0]),
    rule_text(x, T0),
    assertion(T0 == "goal(P) :- near(P, flower, 1)."),
    % a state next to a flower but no tree passes the test without reward
    view3([4-flower], FP),
    assertion(goal_holds(x, FP)),
    add_goal_pair(x, FP, 0, true),
    rule_text(x, T1),
    assertion(\+ goal_holds(x, FP)),
    assertion(T1 == "goal(P) :- near(P, tree, 1).").

test(consistent_rule_is_kept) :-
    fresh(y),
    add_all(y, [[2-tree]-1, []-0, [9-rock]-0]),
    rule_text(y, T0),
    add_all(y, [[4-tree, 9-rock]-1, [1-sand]-0]),
    rule_text(y, T1),
    assertion(T0 == T1).

test(clear) :-
    fresh(z),
    add_all(z, [[2-tree]-1, []-0]),
    induce_goal(z, true),
    clear_goal(z),
    goal_pair_count(z, 0, 0),
    assertion(\+ goal_rule(z, _)),
    induce_goal(z, false).

test(unknown_cells) :-
    fresh(u),
    add_all(u, [[2-tree]-1, []-0]),
    rule_text(u, _),
    view3([2-unknown], P),
    assertion(\+ goal_holds(u, P)).

test(observe_refines_on_disagreement) :-
    fresh(ob),
    view3([], P0), view3([2-tree, 4-flower], P1), view3([4-flower], P2),
    view3([6-tree], P3),
    observe_goal_pair(ob, P0, 0, true, I0),        % no test, no reward: nothing to learn
    assertion(I0 == false),
    observe_goal_pair(ob, P1, 1, true, I1),        % first reward: induce
    assertion(I1 == true),
    goal_rule(ob, T1),
    assertion(T1 == "goal(P) :- near(P, flower, 1)."),
    observe_goal_pair(ob, P2, 0, true, I2),        % false positive: a new negative, refine
    assertion(I2 == true),
    assertion(\+ goal_holds(ob, P2)),
    observe_goal_pair(ob, P3, 1, true, I3),        % predicted: the test is kept
    assertion(I3 == false),
    goal_rule(ob, T3),
    assertion(T3 == "goal(P) :- near(P, tree, 1).").

test(inseparable_allocentric, [error(domain_error(separable_percept, P1))]) :-
    % allocentric torus views: P2 is P1 shifted one column, the same relations to the agent
    clear_goal(al), goal_shape(al, 3, 3),
    P1 = [agent, tree, ground, ground, ground, ground, ground, ground, ground],
    P2 = [ground, agent, tree, ground, ground, ground, ground, ground, ground],
    add_goal_pair(al, P1, 1, _),
    add_goal_pair(al, P2, 0, _),
    induce_goal(al, _).

bounded(M, Bounds, Pairs, T) :-
    fresh(M),
    set_goal_bounds(M, Bounds),
    add_all(M, Pairs),
    rule_text(M, T).

test(bounds_widest_goal) :-
    % one positive, the rock at distance 2 (a corner): `first` keeps the distance met,
    % `widest` any rock, which no negative has; a rock beside the agent passes it only
    Pairs = [[2-tree, 9-rock]-1, []-0, [2-tree]-0],
    bounded(bw1, first, Pairs, T1),
    assertion(T1 == "goal(P) :- near(P, rock, 2)."),
    bounded(bw2, widest, Pairs, T2),
    assertion(T2 == "goal(P) :- within(P, rock, 2)."),
    view3([4-rock], Q),
    assertion(\+ goal_holds(bw1, Q)),
    assertion(goal_holds(bw2, Q)).

test(bounds_widest_stops_at_a_negative) :-
    % a negative with a rock beside the agent: every within(rock, D) holds there, so
    % the distance met stays
    Pairs = [[2-tree, 9-rock]-1, []-0, [2-tree]-0, [4-rock]-0],
    bounded(bw3, widest, Pairs, T),
    assertion(T == "goal(P) :- near(P, rock, 2)."),
    bounded(bw4, first, Pairs, T0),
    assertion(T0 == T).

test(bounds_narrowest_failure) :-
    % failures: no rock anywhere; the negative has a rock at distance 1. `first` says
    % "no rock within 1" (a rock at distance 2 passes as a failure), `narrowest` "no
    % rock within 2", as narrow as the positives allow
    Pairs = [[2-tree]-1, [6-tree]-1, [4-rock, 2-tree]-0],
    bounded(bn1, first, Pairs, T1),
    assertion(T1 == "goal(P) :- none_within(P, rock, 1)."),
    bounded(bn2, narrowest, Pairs, T2),
    assertion(T2 == "goal(P) :- none_within(P, rock, 2)."),
    view3([2-tree, 9-rock], Q),
    assertion(goal_holds(bn1, Q)),
    assertion(\+ goal_holds(bn2, Q)).

test(bounds_bad, [error(type_error(oneof([first, widest, narrowest]), wide))]) :-
    set_goal_bounds(bb, wide).

:- end_tests(goal_induction).

:- begin_tests(goal_terms).

test(rule_terms_round_trip) :-
    fresh(t1),
    add_all(t1, [[2-tree]-1, [4-water]-1, []-0, [1-tree]-0]),
    induce_goal(t1, true),
    goal_rule_terms(t1, Terms),
    goal_rule(t1, T),
    clear_goal(t2), goal_shape(t2, 3, 3),
    set_goal_rule_terms(t2, Terms),
    goal_rule(t2, T).

test(bad_literal, [error(domain_error(goal_literal, near(tree, one)))]) :-
    set_goal_rule_terms(t3, [[near(tree, one)]]).

test(pairs_round_trip, Pairs2 == Pairs) :-
    fresh(t4),
    add_all(t4, [[2-tree]-1, []-0]),
    goal_pairs(t4, Pairs),
    length(Pairs, 2),
    fresh(t5),
    set_goal_pairs(t5, Pairs),
    goal_pairs(t5, Pairs2).

test(attributes_are_not_features) :-
    % a 3x3 view and one attribute: the goal test looks at the grid part
    clear_goal(at), goal_shape(at, 3, 3),
    vocabulary:model_vocabulary(at, V0),
    vocabulary:set_attributes_of_vocab([carrying], V0, V),
    vocabulary:set_model_vocabulary(at, V),
    view3([2-tree], P1), append(P1, [key], Q1),
    view3([], P0), append(P0, [key], Q0),
    add_goal_pair(at, Q1, 1, _),
    add_goal_pair(at, Q0, 0, _),
    induce_goal(at, true),
    goal_rule(at, "goal(P) :- near(P, tree, 1)."),
    assertion(goal_holds(at, Q1)),
    assertion(\+ goal_holds(at, Q0)).

:- end_tests(goal_terms).

% --- missions: attributes read as features, relations between mission and labels ----

% a 3x3 egocentric view with the mission attributes after carrying (the MiniGrid
% adapter's order, lead1/envs/missions.py), all cells empty but the given ones
mission_vocabulary(M) :-
    clear_goal(M),
    vocabulary:paper_vocabulary(3, 3, V0),
    vocabulary:set_attributes_of_vocab(
        [carrying, mission_verb, mission_colour, mission_type, mission_loc,
         mission_colour2, mission_type2, last_action], V0, V),
    vocabulary:set_model_vocabulary(M, V).

mission_percept(Cells, Colour, Carrying, Last, P) :-
    mission_percept(Cells, Colour, door, Carrying, Last, P).
mission_percept(Cells, Colour, Type, Carrying, Last, P) :-
    length(G, 9),
    foldl([L, I, I1]>>( ( memberchk(I-L0, Cells) -> L = L0 ; L = empty ), I1 is I + 1 ),
          G, 1, _),
    append(G, [Carrying, go_to, Colour, Type, none, none, none, Last], P).

% the door of colour C in front of the agent (cell 2), another colour's door right of it
door_percept(C, Other, Last, R, P-R) :-
    atomic_list_concat([door, C, closed], '_', D),
    atomic_list_concat([door, Other, closed], '_', O),
    mission_percept([2-D, 6-O], C, nothing, Last, P).
wrong_door_percept(C, Other, Last, P-0) :-
    % the mission names C, the agent faces the other door
    atomic_list_concat([door, C, closed], '_', D),
    atomic_list_concat([door, Other, closed], '_', O),
    mission_percept([2-O, 6-D], C, nothing, Last, P).

% PutNear: "put the K1 near the K2"; the adapter's attributes after the mission's slots
% (last_action, last_carrying); the agent has just dropped object 1 in front of it (cell 2)
putnear_vocabulary(M) :-
    clear_goal(M),
    vocabulary:paper_vocabulary(3, 3, V0),
    vocabulary:set_attributes_of_vocab(
        [carrying, mission_verb, mission_colour, mission_type, mission_loc,
         mission_colour2, mission_type2, last_action, last_carrying], V0, V),
    vocabulary:set_model_vocabulary(M, V).

putnear_percept(C1-T1, C2-T2, Cell2, Last, LastCarrying, P) :-
    atomic_list_concat([T1, C1], '_', O1),
    atomic_list_concat([T2, C2], '_', O2),
    length(G, 9),
    foldl([L, I, I1]>>( ( I =:= 2 -> L = O1 ; I =:= Cell2 -> L = O2 ; L = empty ),
                        I1 is I + 1 ), G, 1, _),
    append(G, [nothing, put, C1, T1, none, C2, T2, Last, LastCarrying], P).

:- begin_tests(goal_missions).

test(label_features) :-
    findall(F-V, label_feature(door_red_closed, F, V), Fs),
    assertion(Fs == [type-door, colour-red, state-closed]),
    findall(F-V, label_feature(wall, F, V), Ws),
    assertion(Ws == [type-wall]).

test(mission_features) :-
    mission_vocabulary(m1),
    door_percept(red, blue, done, 1, P-_),
    goal_features(m1, P, Fs),
    assertion(memberchk(attr(mission_colour, red), Fs)),
    assertion(memberchk(attr(last_action, done), Fs)),
    assertion(memberchk(obj_at(1, -1, 0), Fs)),
    assertion(memberchk(obj_within(1, 1), Fs)),
    assertion(\+ memberchk(obj_at(1, 0, 1), Fs)),       % the blue door is not the mission's
    assertion(\+ memberchk(obj_in(1, carrying), Fs)),
    assertion(\+ memberchk(obj_at(2, _, _), Fs)),       % no second object in the mission
    % mission features come first, the grid's after them
    Fs = [First|_], assertion(First \= near(_, _)),
    assertion(memberchk(at(-1, 0, door_red_closed), Fs)).

test(relational_goal_carries_to_an_unseen_colour) :-
    % rewarded at the mission's door (red, green) after done; not rewarded at the other
    % door, nor at the right one after another action: the rule relates the mission's
    % colour to the door's, so it holds at a blue or purple door never rewarded
    mission_vocabulary(m2),
    findall(P-R, ( member(C-O, [red-green, green-yellow]),
                   ( door_percept(C, O, done, 1, P-R)
                   ; door_percept(C, O, left, 0, P-R0), R = R0
                   ; wrong_door_percept(C, O, done, P-R)
                   ) ), Pairs0),
    maplist([P-R0, P-R]>>( R = R0 ), Pairs0, Pairs),
    forall(member(P-R, Pairs), add_goal_pair(m2, P, R, _)),
    induce_goal(m2, true),
    goal_rule_terms(m2, Terms),
    assertion(Terms == [[obj_at(1, -1, 0), attr(last_action, done)]]),
    door_percept(blue, purple, done, 1, Blue-_),
    assertion(goal_holds(m2, Blue)),
    wrong_door_percept(purple, blue, done, Wrong-_),
    assertion(\+ goal_holds(m2, Wrong)),
    door_percept(purple, blue, forward, 1, NotDone-_),
    assertion(\+ goal_holds(m2, NotDone)).

test(preferred_over_the_label_on_one_colour) :-
    % one colour only: obj_at and at(-1, 0, door_red_closed) separate alike; the relation
    % is preferred, so the rule carries to other colours from the start
    mission_vocabulary(m3),
    door_percept(red, green, done, 1, P1-_),
    wrong_door_percept(red, green, done, P2-_),
    door_percept(red, green, left, 0, P3-_),
    add_goal_pair(m3, P1, 1, _), add_goal_pair(m3, P2, 0, _), add_goal_pair(m3, P3, 0, _),
    induce_goal(m3, true),
    door_percept(yellow, grey, done, 1, Y-_),
    assertion(goal_holds(m3, Y)).

test(carried_object_and_negation) :-
    % Fetch: a failure is carrying something that is not the mission's object
    mission_vocabulary(m4),
    mission_percept([], red, key, key_red, pickup, Right),
    mission_percept([], red, key, key_blue, pickup, Wrong),
    mission_percept([], green, ball, key_red, pickup, Wrong2),
    mission_percept([2-key_red], red, key, nothing, left, Idle),
    assertion(( goal_features(m4, Right, FR), memberchk(obj_in(1, carrying), FR) )),
    add_goal_pair(m4, Wrong, 1, _), add_goal_pair(m4, Wrong2, 1, _),
    add_goal_pair(m4, Right, 0, _), add_goal_pair(m4, Idle, 0, _),
    induce_goal(m4, true),
    goal_rule_terms(m4, [Term]),
    assertion(memberchk(no_obj_in(1, carrying), Term)),
    mission_percept([], green, ball, ball_grey, pickup, Other),
    assertion(goal_holds(m4, Other)),
    mission_percept([], green, ball, ball_green, pickup, Fine),
    assertion(\+ goal_holds(m4, Fine)).

test(mission_terms_round_trip) :-
    mission_vocabulary(m5),
    Terms = [[obj_at(1, -1, 0), attr(last_action, done)], [no_obj_in(2, carrying), obj_within(2, 2)]],
    set_goal_rule_terms(m5, Terms),
    goal_rule_terms(m5, Back),
    assertion(Back == Terms),
    goal_rule(m5, Text),
    assertion(sub_string(Text, _, _, _, "obj_at(P, 1, -1, 0), attr(P, last_action, done)")).

test(no_mission_attributes_no_mission_features) :-
    % a model whose attributes name no mission slot reads the grid only, as before
    clear_goal(m6),
    vocabulary:paper_vocabulary(3, 3, V0),
    vocabulary:set_attributes_of_vocab([carrying], V0, V),
    vocabulary:set_model_vocabulary(m6, V),
    view3([2-tree], G), append(G, [key], P),
    goal_features(m6, P, Fs),
    goal_features(m6, G, Fs).

test(mission_contradiction_in_labels) :-
    % PutNear's case: a drop of a carried object (failure) and a drop with nothing carried
    % show the same percept; the message lists the attributes read and their values
    mission_vocabulary(m7),
    mission_percept([2-box_red], red, nothing, drop, P),
    add_goal_pair(m7, P, 0, _),
    catch(add_goal_pair(m7, P, 1, _), error(lead1_reward_contradiction(Msg), _), true),
    assertion(sub_string(Msg, _, _, _, "its 9 grid cells and its attributes carrying, mission_verb, ")),
    assertion(sub_string(Msg, _, _, _, "the cell above it box_red; attributes: carrying nothing, mission_verb go_to")),
    assertion(\+ sub_string(Msg, _, _, _, "[")).

test(objects_near_each_other) :-
    putnear_vocabulary(m8),
    putnear_percept(red-key, blue-ball, 1, drop, key_red, Near),
    putnear_percept(red-key, blue-ball, 9, drop, key_red, Far),
    goal_features(m8, Near, FN),
    assertion(memberchk(obj_near(1, 2), FN)),
    assertion(memberchk(obj_near(2, 1), FN)),
    assertion(memberchk(obj_in(1, last_carrying), FN)),
    goal_features(m8, Far, FF),
    assertion(\+ memberchk(obj_near(_, _), FF)).

test(put_near_carries_to_unseen_colours) :-
    % rewarded after dropping object 1 next to object 2; not after dropping it away from
    % object 2, nor after a drop with nothing carried next to it: the rule relates the two
    % objects, so it holds for colours never rewarded
    putnear_vocabulary(m9),
    forall(member(A-B-Near-Far, [red-blue-1-9, green-yellow-3-7, grey-red-6-8]),
           ( putnear_percept(A-key, B-ball, Near, drop, _, _),
             atomic_list_concat([key, A], '_', K),
             putnear_percept(A-key, B-ball, Near, drop, K, P1),
             putnear_percept(A-key, B-ball, Far, drop, K, P2),
             putnear_percept(A-key, B-ball, Near, drop, nothing, P3),
             putnear_percept(A-key, B-ball, Near, left, K, P4),
             add_goal_pair(m9, P1, 1, _), add_goal_pair(m9, P2, 0, _),
             add_goal_pair(m9, P3, 0, _), add_goal_pair(m9, P4, 0, _) )),
    induce_goal(m9, true),
    goal_rule_terms(m9, [Term]),
    assertion(memberchk(obj_near(_, _), Term)),
    putnear_percept(purple-key, grey-ball, 3, drop, key_purple, New),
    assertion(goal_holds(m9, New)),
    putnear_percept(purple-key, grey-ball, 7, drop, key_purple, NewFar),
    assertion(\+ goal_holds(m9, NewFar)),
    goal_rule(m9, Text),
    assertion(sub_string(Text, _, _, _, "obj_near(P, ")).

test(mission_reference) :-
    % PutNear: the second object (the ball), not the one the agent moves
    putnear_vocabulary(m10),
    putnear_percept(red-key, blue-ball, 6, drop, key_red, P1),
    mission_reference(m10, P1, Place1),
    assertion(Place1 == cells(1)),
    % the ball gone from the grid (a toggled box leaves nothing)
    putnear_percept(red-key, blue-ball, 2, drop, key_red, P2),
    mission_reference(m10, P2, Place2),
    assertion(Place2 == cells(0)),
    % one object named: that one, carried or in the grid; doors keep their colour
    mission_vocabulary(m11),
    mission_percept([2-key_red], red, key, nothing, left, P3),
    mission_reference(m11, P3, Place3),
    assertion(Place3 == cells(1)),
    mission_percept([], red, key, key_red, pickup, P4),
    mission_reference(m11, P4, Place4),
    assertion(Place4 == carried),
    mission_percept([2-door_red_open, 4-door_red_closed], red, nothing, toggle, P5),
    mission_reference(m11, P5, Place5),
    assertion(Place5 == cells(2)),
    % no object named (every slot none), and no mission slots at all
    length(G, 9), maplist(=(empty), G),
    append(G, [nothing, none, none, none, none, none, none, left], P6),
    mission_reference(m11, P6, Place6),
    assertion(Place6 == none),
    clear_goal(m12), goal_shape(m12, 3, 3),
    mission_reference(m12, G, Place7),
    assertion(Place7 == none).

:- end_tests(goal_missions).

% --- twin features (set_goal_twins/2) -------------------------------------------------

:- begin_tests(goal_twins).

% a 3x3 egocentric view: the object ahead (cell 2), the object remembered in a corner
% (cell 7, "seen before") and another object in cell 9
twin_view(Ahead, Seen, Other, [wall, Ahead, wall, empty, empty, empty, Seen, empty, Other]).

test(no_twin_features_unless_set) :-
    fresh(t0),
    twin_view(key, key, ball, P),
    goal_features(t0, P, Fs),
    assertion(\+ memberchk(twin(_, _), Fs)).

test(twin_features_exactly_two) :-
    fresh(t1), set_goal_twins(t1, true),
    twin_view(key, key, ball, P),
    goal_features(t1, P, Fs),
    findall(DR-DC, member(twin(DR, DC), Fs), Ts),
    % key twice (ahead and the corner); wall twice too (the two cells beside the object
    % ahead); ball once and empty five times: no twin
    assertion(Ts == [-1-(-1), -1-0, -1-1, 1-(-1)]).

test(goal_relates_the_object_ahead_to_the_one_seen) :-
    % rewarded where the object ahead matches the one seen, whatever its kind; a rule
    % learned from keys holds for balls, never rewarded
    fresh(t2), set_goal_twins(t2, true),
    forall(member(A-S-O-R, [key-key-ball-1, ball-key-key-0, key-ball-ball-0]),
           ( twin_view(A, S, O, P), add_goal_pair(t2, P, R, _) )),
    induce_goal(t2, true),
    goal_rule(t2, Text),
    assertion(Text == "goal(P) :- twin(P, -1, 0)."),
    twin_view(ball, ball, key, Ball),
    assertion(goal_holds(t2, Ball)),
    twin_view(ball, key, key, Wrong),
    assertion(\+ goal_holds(t2, Wrong)),
    twin_view(ball, ball, ball, Three),
    assertion(\+ goal_holds(t2, Three)).

test(no_twin_negation) :-
    fresh(t3), set_goal_twins(t3, true),
    % rewarded where the object ahead is the only one of its kind
    forall(member(A-S-R, [ball-key-1, key-key-0, ball-ball-0]),
           ( twin_view(A, S, empty, P), add_goal_pair(t3, P, R, _) )),
    induce_goal(t3, true),
    goal_rule_terms(t3, Terms),
    assertion(Terms == [[no_twin(-1, 0)]]),
    twin_view(key, ball, empty, New),
    assertion(goal_holds(t3, New)).

test(bad_twins, [error(type_error(boolean, maybe))]) :-
    set_goal_twins(t4, maybe).

:- end_tests(goal_twins).

