%   Tests of rules.pl: model files (vocabulary, trees, goal test) written and read back.
%   The trees are hand-written and given to tree:set_model_trees/2, so these tests need
%   nothing of the learner's search.

:- use_module('../rules').
:- use_module('../goal').
:- use_module('../vocabulary').
:- use_module(library(plunit)).
:- use_module(library(lists)).

%   A 3x3 model: an action split at the root, nested cell splits, other branches, an
%   action test below the root, class and copy leaves; cell 2 has no action test, cells
%   5..9 have no tree.
sample_tree(1, split(action,
                     [ left-leaf(copy(2)),
                       right-split(cell(5), [rock-leaf(copy(1)), tree-leaf(copy(1))],
                                   leaf(copy(3)))
                     ],
                     leaf(class(ground)))).
sample_tree(2, leaf(class(sand))).
sample_tree(3, split(cell(4), [rock-split(action, [up-leaf(class(rock))], leaf(copy(7)))],
                     none)).
sample_tree(4, split(action, [down-leaf(class(rock))], leaf(class(water)))).

put_sample(Model) :-
    findall(C-T, sample_tree(C, T), Pairs),
    tree:set_model_trees(Model, Pairs),
    set_model_shape(Model, 3, 3).

trees(Model, Trees) :-
    findall(C-T, tree:model_tree(Model, C, T), Trees0),
    msort(Trees0, Trees).

tmp_model_file(File) :-
    tmp_file_stream(text, File, S),
    close(S).

write_text(File, Text) :-
    setup_call_cleanup(open(File, write, S), write(S, Text), close(S)).

load_error(Text, Line, Fragment) :-
    tmp_model_file(File),
    write_text(File, Text),
    catch(( load_model(bad, File), Line = none ),
          error(lead1_model_file(F, Line, Message), _),
          true),
    delete_file(File),
    F == File,
    once(sub_atom(Message, _, _, _, Fragment)).

:- begin_tests(rules_files).

test(round_trip, Loaded == Saved) :-
    put_sample(m1),
    tmp_model_file(File),
    save_model(m1, File),
    load_model(m2, File),
    delete_file(File),
    trees(m1, Saved0), pairs_values(Saved0, Saved),
    trees(m2, Loaded0), pairs_values(Loaded0, Loaded),
    model_shape(m2, 3, 3).

test(reload_replaces, Cells == [2]) :-
    put_sample(m3),
    tmp_model_file(F1), save_model(m3, F1),
    retractall(tree:model_tree(m3, _, _)),
    assertz(tree:model_tree(m3, 2, leaf(class(rock)))),
    tmp_model_file(F2), save_model(m3, F2),
    load_model(m4, F1),
    load_model(m4, F2),
    delete_file(F1), delete_file(F2),
    findall(C, tree:model_tree(m4, C, _), Cells),
    tree:model_tree(m4, 2, leaf(class(rock))).

test(plain_prolog_predicts) :-
    put_sample(m5),
    tmp_model_file(File),
    save_model(m5, File),
    m5file:consult(File),
    delete_file(File),
    P = [a, b, c, rock, tree, f, g, h, i],
    findall(C-L, m5file:next(C, right, P, L), Right),
    assertion(Right == [1-a, 2-sand, 3-g, 4-water]),
    findall(C-L, m5file:next(C, up, P, L), Up),
    assertion(Up == [1-ground, 2-sand, 3-rock, 4-water]),
    findall(C-L, m5file:next(C, down, [a, b, c, d, e, f, g, h, i], L), Down),
    assertion(Down == [1-ground, 2-sand, 4-rock]),
    m5file:shape(3, 3).

test(whole_or_nothing, [error(existence_error(model_shape, noshape), _)]) :-
    tree:set_model_trees(noshape, []),
    tmp_model_file(File),
    delete_file(File),
    save_model(noshape, File).

test(no_temp_left_behind) :-
    put_sample(m6),
    tmp_model_file(File),
    save_model(m6, File),
    save_model(m6, File),
    file_directory_name(File, Dir),
    file_base_name(File, Base),
    directory_files(Dir, Entries),
    forall(member(E, Entries),
           assertion(\+ ( sub_atom(E, 0, _, _, '.'), sub_atom(E, _, _, _, Base),
                          sub_atom(E, _, _, 0, '.tmp') ))),
    delete_file(File).

:- end_tests(rules_files).

:- begin_tests(rules_damaged).

test(syntax_error, Line == 3) :-
    load_error("shape(3, 3).\nnext(1, _, _, sand).\nnext(2, _, _, rock\n", Line, 'syntax error').

test(unknown_clause, Line == 3) :-
    load_error("shape(3, 3).\nnext(1, _, _, sand).\nnxt(2, _, _, rock).\n", Line, 'unknown clause').

test(directive, Line == 2) :-
    load_error("shape(3, 3).\n:- initialization(halt).\n", Line, 'directive').

test(bad_cell, Line == 2) :-
    load_error("shape(3, 3).\nnext(10, _, _, sand).\n", Line, 'not a cell').

test(bad_condition, Line == 2) :-
    load_error("shape(3, 3).\nnext(1, _, P, sand) :- nth0(1, P, rock).\n", Line, 'condition').

test(inconsistent_first_tests, Line == 3) :-
    load_error("shape(3, 3).\nnext(1, right, _, sand).\nnext(1, _, P, rock) :- nth1(2, P, rock).\n",
               Line, 'inconsistent').

test(inconsistent_other, Line == 3) :-
    load_error("shape(3, 3).\nnext(1, _, P, sand) :- nth1(2, P, rock).\nnext(1, _, P, L) :- nth1(2, P, V), \\+ memberchk(V, [tree]), nth1(3, P, L).\n",
               Line, 'other branch').

test(no_shape, Line == 0) :-
    load_error("next(1, _, _, sand).\n", Line, 'shape').

test(damaged_changes_nothing, Trees == Before) :-
    put_sample(keep),
    trees(keep, Before),
    tmp_model_file(File),
    write_text(File, "shape(3, 3).\nnext(1, _, _, sand).\nnxt(2, _, _, rock).\n"),
    catch(load_model(keep, File), error(lead1_model_file(_, _, _), _), true),
    delete_file(File),
    trees(keep, Trees).

test(foreign_goal_clause, Line == 3) :-
    % goal/1 clauses must be those goal.pl induces
    load_error("shape(3, 3).\nnext(1, _, _, sand).\ngoal(P) :- near(P, tree).\n", Line, 'goal test clause').

test(unknown_clause_is_named, Line == 3) :-
    load_error("shape(3, 3).\nnext(1, _, _, sand).\nfar(_).\n", Line, 'unknown clause for far/1').

:- end_tests(rules_damaged).

:- begin_tests(rules_vocabulary).

%   A 2x2 view and one attribute (cell 5), six actions none of which is the paper's.
mg_vocab(V) :-
    make_vocab([height(2), width(2), actions([left, right, forward, pickup, drop, toggle]),
                labels([empty, wall, key_red, nothing]), attributes([carrying]),
                wraps(false)], V).

mg_trees([ 1-split(action, [forward-leaf(copy(3)), left-leaf(copy(2))], leaf(copy(1))),
           2-split(cell(1), [wall-leaf(class(wall))], leaf(class(empty))),
           5-split(action, [pickup-split(cell(1), [key_red-leaf(copy(1))], leaf(copy(5)))],
                   leaf(copy(5)))
         ]).

put_mg(M) :-
    mg_vocab(V),
    set_model_vocabulary(M, V),
    mg_trees(Ts),
    tree:set_model_trees(M, Ts).

file_text(File, Text) :-
    read_file_to_string(File, Text, []).

test(round_trip_any_vocabulary) :-
    put_mg(v1),
    tmp_model_file(File),
    save_model(v1, File),
    load_model(v2, File),
    file_text(File, Text),
    delete_file(File),
    trees(v1, T1), trees(v2, T2),
    assertion(T1 == T2),
    model_vocabulary(v1, V1), model_vocabulary(v2, V2),
    assertion(V1 == V2),
    % the other branch of an action test names the model's own actions
    assertion(sub_string(Text, _, _, _, "member(A, [drop, pickup, right, toggle])")),
    split_string(Text, " ,()[].\n:%'", "", Words),
    assertion(\+ memberchk("up", Words)),
    assertion(\+ memberchk("down", Words)),
    assertion(sub_string(Text, _, _, _, "actions([left, right, forward, pickup, drop, toggle]).")),
    assertion(sub_string(Text, _, _, _, "attributes([carrying]).")),
    assertion(sub_string(Text, _, _, _, "% cell 5 (attribute carrying)")).

test(plain_prolog_answers_attributes) :-
    put_mg(v3),
    tmp_model_file(File),
    save_model(v3, File),
    load_files(v3file:File, [silent(true)]),
    delete_file(File),
    once(v3file:next(5, pickup, [key_red, empty, empty, empty, nothing], L1)),
    assertion(L1 == key_red),
    once(v3file:next(5, toggle, [key_red, empty, empty, empty, nothing], L2)),
    assertion(L2 == nothing),
    once(v3file:next(1, drop, [key_red, empty, wall, empty, nothing], L3)),
    assertion(L3 == key_red).

test(unknown_action_is_refused, Line == 7) :-
    load_error("shape(1, 1).\nactions([left]).\nlabels([a]).\nattributes([]).\nwraps(false).\nnext(1, left, _, a).\nnext(1, up, _, a).\n",
               Line, 'unknown action up').

test(unknown_label_is_refused, Line == 6) :-
    load_error("shape(1, 1).\nactions([left]).\nlabels([a]).\nattributes([]).\nwraps(false).\nnext(1, _, P, b) :- nth1(1, P, a).\n",
               Line, 'unknown label b').

test(unknown_label_in_a_test_is_refused, Line == 6) :-
    load_error("shape(1, 1).\nactions([left]).\nlabels([a]).\nattributes([]).\nwraps(false).\nnext(1, _, P, a) :- nth1(1, P, c).\n",
               Line, 'unknown label c').

test(attribute_cells_follow_the_grid, Line == 6) :-
    load_error("shape(1, 1).\nactions([left]).\nlabels([a]).\nattributes([x]).\nwraps(false).\nnext(3, _, _, a).\n",
               Line, 'not a cell of the percept (1..2)').

test(partial_vocabulary_is_refused, Line == 0) :-
    load_error("shape(1, 1).\nactions([left]).\nnext(1, _, _, a).\n", Line, 'no labels/1 fact').

test(a_second_actions_fact, Line == 3) :-
    load_error("shape(1, 1).\nactions([left]).\nactions([right]).\n", Line, 'a second actions/1').

test(file_without_vocabulary_is_the_paper_vocabulary) :-
    tmp_model_file(File),
    write_text(File, "shape(3, 3).\nnext(1, up, _, sand).\n"),
    load_model(old, File),
    delete_file(File),
    model_vocabulary(old, V),
    paper_vocabulary(3, 3, V).

test(save_declares_what_the_trees_use) :-
    % a label (lava) and an action (jump) the model met after its vocabulary was set
    put_mg(v4),
    tree:set_model_trees(v4, [1-split(action, [jump-leaf(class(lava))], leaf(copy(1)))]),
    tmp_model_file(File),
    save_model(v4, File),
    load_model(v4back, File),
    delete_file(File),
    model_vocabulary(v4back, V),
    vocab_labels(V, Ls),
    vocab_actions(V, As),
    assertion(Ls == [empty, wall, key_red, nothing, lava]),
    assertion(As == [left, right, forward, pickup, drop, toggle, jump]),
    trees(v4back, Trees),
    assertion(Trees == [1-split(action, [jump-leaf(class(lava))], leaf(copy(1)))]).

:- end_tests(rules_vocabulary).

:- begin_tests(rules_lists).

test(tree_list, Cells == [[2, [class, sand]],
                          [3, [split, cell, 4, [[rock, [split, action, 0, [[up, [class, rock]]], [copy, 7]]]], none]]]) :-
    sample_tree(3, T3), sample_tree(2, T2),
    tree:set_model_trees(l1, [3-T3, 2-T2]),
    model_tree_list(l1, Cells).

:- end_tests(rules_lists).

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

:- begin_tests(goal_clauses).

round_trip(M, M2) :-
    goal_clauses(M, Cs),
    goal_rule(M, T),
    clear_goal(M2), goal_shape(M2, 3, 3),
    set_goal_clauses(M2, Cs),
    goal_rule(M2, T2),
    assertion(T2 == T),
    forall(( between(1, 9, I), member(L, [tree, rock, water, sand]) ),
           ( view3([I-L], P),
             ( goal_holds(M, P) -> assertion(goal_holds(M2, P))
             ; assertion(\+ goal_holds(M2, P)) ) )).

test(round_trip_conjunction) :-
    fresh(c1),
    add_all(c1, [[2-tree, 5-sand]-1, [4-tree, 5-sand]-1,
                 [2-tree]-0, [5-sand]-0, [5-sand, 1-tree]-0]),
    induce_goal(c1, true),
    round_trip(c1, c2).

test(round_trip_disjunction_negation_at) :-
    fresh(c3),
    add_all(c3, [[2-tree]-1, [4-water]-1, [8-tree]-1, [6-water]-1,
                 []-0, [1-tree]-0, [9-water]-0, [3-rock]-0]),
    induce_goal(c3, [max_literals(1)], true),
    goal_clauses(c3, Cs0),
    % a hand-made rule in the same form: every literal kind
    Extra = (goal(P) :- at(P, -1, 1, rock), none_within(P, sand, 1), within(P, flower, 2)),
    set_goal_clauses(c3, [Extra|Cs0]),
    goal_rule(c3, T),
    assertion(once(sub_string(T, _, _, _, "at(P, -1, 1, rock)"))),
    round_trip(c3, c4).

test(round_trip_everything) :-
    fresh(c5),
    add_all(c5, [[2-tree]-1]),
    induce_goal(c5, true),
    goal_clauses(c5, Cs),
    assertion(memberchk(goal(_), Cs)),
    round_trip(c5, c6).

test(examples_round_trip) :-
    fresh(c7),
    add_all(c7, [[2-tree]-1, []-0, [9-rock]-0]),
    induce_goal(c7, true),
    goal_example_clauses(c7, Es),
    length(Es, 3),
    goal_clauses(c7, Cs),
    append(Cs, Es, All),
    clear_goal(c8), goal_shape(c8, 3, 3),
    set_goal_clauses(c8, All),
    goal_pair_count(c8, 1, 2),
    goal_rule(c8, T), goal_rule(c7, T).

test(reload_replaces) :-
    fresh(c9),
    add_all(c9, [[2-tree]-1, []-0]),
    induce_goal(c9, true),
    set_goal_clauses(c9, [(goal(P) :- near(P, rock, 2))]),
    goal_rule(c9, T),
    assertion(T == "goal(P) :- near(P, rock, 2)."),
    set_goal_clauses(c9, []),
    assertion(\+ goal_rule(c9, _)).

test(bad_clause, [error(domain_error(goal_clause, _))]) :-
    set_goal_clauses(b, [(goal(P) :- member(P, [a]))]).

test(bad_literal_argument, [error(domain_error(goal_clause, _))]) :-
    set_goal_clauses(b, [(goal(P) :- near(P, tree, one))]).

test(foreign_clause, [error(domain_error(goal_clause, _))]) :-
    set_goal_clauses(b, [(near(P, L, D) :- member(P-L-D, []))]).

test(bad_clause_changes_nothing) :-
    fresh(c10),
    add_all(c10, [[2-tree]-1, []-0]),
    rule_text(c10, T0),
    catch(set_goal_clauses(c10, [(goal(P) :- near(P, rock, 1)), foo(1)]), _, true),
    goal_rule(c10, T1),
    assertion(T0 == T1).

test(emitted_clauses_load_on_their_own) :-
    % the clauses and a shape/2 fact, written as a file and loaded into a module of their
    % own: goal/1 there agrees with goal_holds/2
    fresh(pl),
    add_all(pl, [[2-tree]-1, [4-water, 1-rock]-1, [8-tree, 5-sand]-1, [6-flower]-0,
                 []-0, [1-tree]-0, [9-water]-0, [3-rock]-0, [2-rock, 4-tree]-1,
                 [2-sand, 3-sand]-0, [7-water, 8-water]-1, [3-rock, 2-sand]-1]),
    induce_goal(pl, true),
    goal_clauses(pl, Cs),
    tmp_file_stream(text, File, Out),
    format(Out, "shape(3, 3).~n", []),
    forall(member(C, Cs), portray_clause(Out, C)),
    close(Out),
    load_files(goal_plain:File, [silent(true)]),
    delete_file(File),
    forall(( between(1, 9, I), member(L, [tree, rock, water, sand, flower]),
             between(1, 9, J), member(L2, [tree, rock]) ),
           ( view3([I-L, J-L2], P),
             ( goal_holds(pl, P) -> G = 1 ; G = 0 ),
             ( goal_plain:goal(P) -> F = 1 ; F = 0 ),
             assertion(G == F) )).

:- end_tests(goal_clauses).

% --- mission literals in model files (goal.pl's mission features) --------------------

mission_model(M) :-
    clear_goal(M),
    paper_vocabulary(3, 3, V0),
    set_attributes_of_vocab([carrying, mission_verb, mission_colour, mission_type, mission_loc,
                             mission_colour2, mission_type2, last_action], V0, V1),
    vocab_labels(V1, Ls0),
    append(Ls0, [empty, door_red_closed, door_blue_closed, nothing, go_to, red, blue, door,
                 none, done, left], Ls),
    set_labels_of_vocab(Ls, V1, V),
    set_model_vocabulary(M, V),
    tree:set_model_trees(M, []).

mission_view(Front, Colour, Last, P) :-
    append([empty, Front, empty, empty, empty, empty, empty, empty, empty],
           [nothing, go_to, Colour, door, none, none, none, Last], P).

:- begin_tests(rules_missions).

test(mission_goal_round_trip_and_plain_prolog) :-
    mission_model(mm),
    mission_view(door_red_closed, red, done, P1),
    mission_view(door_blue_closed, red, done, P2),
    mission_view(door_red_closed, red, left, P3),
    add_goal_pair(mm, P1, 1, _), add_goal_pair(mm, P2, 0, _), add_goal_pair(mm, P3, 0, _),
    induce_goal(mm, true),
    goal_rule_terms(mm, Terms),
    assertion(Terms == [[obj_within(1, 1), attr(last_action, done)]]),
    tmp_model_file(File),
    save_model(mm, File),
    load_model(mm2, File),
    goal_rule_terms(mm2, Terms2),
    assertion(Terms2 == Terms),
    goal_pairs(mm, Pairs), goal_pairs(mm2, Pairs2),
    assertion(Pairs2 == Pairs),
    load_files(mission_plain:File, [silent(true)]),
    delete_file(File),
    mission_view(door_blue_closed, blue, done, Blue),
    assertion(goal_holds(mm2, Blue)),
    assertion(mission_plain:goal(Blue)),
    forall(member(P, [P2, P3]), assertion(\+ mission_plain:goal(P))).

:- end_tests(rules_missions).

% --- twin literals in model files (goal.pl's twin features) ----------------------------

:- begin_tests(rules_twins).

twin_view3(Ahead, Seen, [wall, Ahead, wall, empty, empty, empty, Seen, empty, empty]).

test(twin_goal_round_trip_and_plain_prolog) :-
    clear_goal(tw),
    paper_vocabulary(3, 3, V0),
    vocab_labels(V0, Ls0),
    append(Ls0, [empty, key, ball], Ls),
    set_labels_of_vocab(Ls, V0, V),
    set_model_vocabulary(tw, V),
    tree:set_model_trees(tw, []),
    set_goal_twins(tw, true),
    forall(member(A-S-R, [key-key-1, ball-key-0, key-ball-0]),
           ( twin_view3(A, S, P), add_goal_pair(tw, P, R, _) )),
    induce_goal(tw, true),
    goal_rule_terms(tw, Terms),
    assertion(Terms == [[twin(-1, 0)]]),
    tmp_model_file(File),
    save_model(tw, File),
    load_model(tw2, File),
    goal_rule_terms(tw2, Terms2),
    assertion(Terms2 == Terms),
    load_files(twin_plain:File, [silent(true)]),
    delete_file(File),
    twin_view3(ball, ball, Ball),
    assertion(goal_holds(tw2, Ball)),
    assertion(twin_plain:goal(Ball)),
    twin_view3(ball, key, Wrong),
    assertion(\+ twin_plain:goal(Wrong)),
    assertion(\+ goal_holds(tw2, Wrong)).

:- end_tests(rules_twins).

