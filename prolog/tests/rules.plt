%   Tests of rules.pl: model files written from trees and read back.
%   The trees are hand-written facts in tree:model_tree/3 (declared here, so these tests
%   need nothing of the learner).

:- dynamic tree:model_tree/3.
:- use_module('../rules').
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
    retractall(tree:model_tree(Model, _, _)),
    forall(sample_tree(C, T), assertz(tree:model_tree(Model, C, T))),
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
    retractall(tree:model_tree(noshape, _, _)),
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

test(goal_clauses_without_goal_module) :-
    % goal/1 and what it calls are the goal test's; with no goal module they are accepted
    tmp_model_file(File),
    write_text(File, "shape(3, 3).\nnext(1, _, _, sand).\ngoal(P) :- near(P, tree).\nnear(P, L) :- memberchk(L, P).\ngoal_example(3, 3, 1, [a]).\n"),
    load_model(goalfile, File),
    delete_file(File),
    findall(C, tree:model_tree(goalfile, C, _), [1]).

test(clause_not_reached_from_goal, Line == 4) :-
    load_error("shape(3, 3).\ngoal(P) :- near(P, tree).\nnear(P, L) :- memberchk(L, P).\nfar(_).\n",
               Line, 'unknown clause for far/1').

:- end_tests(rules_damaged).

:- begin_tests(rules_lists).

test(tree_list, Cells == [[2, [class, sand]],
                          [3, [split, cell, 4, [[rock, [split, action, 0, [[up, [class, rock]]], [copy, 7]]]], none]]]) :-
    retractall(tree:model_tree(l1, _, _)),
    sample_tree(3, T3), sample_tree(2, T2),
    assertz(tree:model_tree(l1, 3, T3)),
    assertz(tree:model_tree(l1, 2, T2)),
    model_tree_list(l1, Cells).

test(learn_options, Opts == [max_depth(3), search(paper)]) :-
    learn_options([[max_depth, 3], [search, paper]], Opts).

:- end_tests(rules_lists).
