:- use_module('../learner/tree').
:- use_module('../learner/tree_laws').
:- use_module('../vocabulary').

:- begin_tests(tree_laws).

% a 3x3 torus model: after right, cell 1 becomes rock where cell 5 (the agent) is rock,
% else takes the label of cell 2 (its right neighbour); after up it keeps its label
setup_law(M) :-
    make_vocab([height(3), width(3), actions([up, right]), labels([ground, rock]),
                attributes([]), wraps(true)], V),
    set_model_vocabulary(M, V),
    tree:set_model_trees(M, [1-split(action, [right-split(cell(5), [rock-leaf(class(rock))],
                                                             leaf(copy(2)))],
                                     leaf(copy(1)))]).

test(restricted_and_read_relative) :-
    setup_law(l1),
    action_laws(l1, right, [[1, Abs, Agent, Cell, Legend]|Others]),
    % under "cell 5 is rock", "becomes rock" is "takes the label of cell 5"
    assertion(Abs == [split, 5, [[rock, [copy, 5]]], [copy, 2]]),
    assertion(Agent == [split, ['A', 0, 0], [[rock, [copy, ['C', 1, 1]]]], [copy, ['C', 0, 1]]]),
    assertion(Cell == [split, ['C', 1, 1], [[rock, [copy, ['C', 1, 1]]]], [copy, ['C', 0, 1]]]),
    assertion(Legend == [[['A', 0, 0], 5], [['C', 0, 1], 2], [['C', 1, 1], 5]]),
    length(Others, 8),
    forall(member([_, A, _, _, _], Others), A == [none]).

test(an_action_that_keeps_the_label) :-
    setup_law(l2),
    action_laws(l2, up, [[1, Abs, Agent, _, _]|_]),
    assertion(Abs == [copy, 1]),
    assertion(Agent == [copy, ['C', 0, 0]]).

:- end_tests(tree_laws).
