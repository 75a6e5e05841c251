:- use_module('../experience').
:- use_module('../learner/tree').
:- use_module('../learner/tree_relative').
:- use_module('../lead1_api', [new_model/8]).
:- use_module(library(lists)).
:- use_module(library(random)).
:- use_module(library(pairs)).

cleanup(M) :- clear_experience(M), clear_model(M).

%   A 5x5 view that does not wrap, the agent at cell 13. Cells 3 (two ahead) and 8 (the
%   cell in front) always hold the same label; the agent's cell becomes x where the cell
%   in front is a, else keeps y; every other cell keeps its label. Both cells split the
%   agent's cell's instances alike (the same utility); the lower index is cell 3.
proxy_world(M) :-
    cleanup(M),
    new_model(M, 5, 5, [go], [a, b, x, y], [], @(false), _{}),
    set_random(seed(7)),
    forall(between(1, 40, _),
           (   findall(V, ( between(1, 25, _), random_member(V, [a, b]) ), P0),
               nth1(8, P0, F),
               set_nth1(3, P0, F, P1), set_nth1(13, P1, y, P),
               (   F == a -> set_nth1(13, P, x, N) ; N = P ),
               experience:add_transition(M, P, go, N, _)
           )).

set_nth1(I, L0, V, L) :-
    nth1(I, L0, _, Rest),
    nth1(I, L, V, Rest).

root_attr(split(A, _, _), A).

:- begin_tests(near_first).

test(shallowest_takes_the_lower_index_relative_the_cell_in_front,
     [cleanup(cleanup(t_near))]) :-
    proxy_world(t_near),
    learn_model(t_near, [search(shallowest)]),
    model_tree(t_near, 13, T1), root_attr(T1, A1),
    learn_model(t_near, [search(relative)]),
    model_tree(t_near, 13, T2), root_attr(T2, A2),
    assertion(A1 == cell(3)),
    assertion(A2 == cell(8)).

test(near_rank_orders_action_attributes_then_distance) :-
    tree:near_rank(3, 3, 10, R),
    R = ranked(r(4, 3, 4, 3, 2, 3, 4, 3, 4, 1, 0), Groups),
    Groups == [[11], [10], [5], [2, 4, 6, 8], [1, 3, 7, 9]].

:- end_tests(near_first).

%   5x5 view, no wrap, agent cell 13 at (2, 2); cell 8 is offset (-1, 0), cell 12 (0, -1)
:- begin_tests(law_forms).

test(rotated_copy_reads_as_rotation) :-
    % after `left`, the cell in front (8, offset (-1, 0)) shows what was at (0, -1): 12
    relative_tree(leaf(copy(12)), 8, 5-5, false, R1),
    R1 == leaf(r(1)),
    relative_tree(leaf(copy(14)), 8, 5-5, false, R3),      % (0, 1): right
    R3 == leaf(r(3)),
    relative_tree(leaf(copy(18)), 8, 5-5, false, R2),      % (1, 0): half a turn
    R2 == leaf(r(2)).

test(translation_agents_cell_and_wrapping_views_read_as_offsets) :-
    relative_tree(leaf(copy(3)), 8, 5-5, false, T),         % one up: a translation
    T == leaf(c(-1, 0)),
    relative_tree(leaf(copy(13)), 13, 5-5, false, A),       % the agent's own cell
    A == leaf(c(0, 0)),
    relative_tree(leaf(copy(12)), 8, 5-5, true, W),         % a torus: no rotation
    W == leaf(c(1, -1)).

test(attribute_tests_and_copies_read_as_attributes) :-
    relative_tree(split(cell(26), [nothing-leaf(copy(26)), key-leaf(copy(8))], none),
                  26, 5-5, false, R),
    R == split(x(1), [nothing-leaf(x(1)), key-leaf(a(-1, 0))], none),
    relative_tree(split(cell(8), [wall-leaf(class(wall))], none), 3, 5-5, false, S),
    S == split(a(-1, 0), [wall-leaf(class(wall))], none).

test(law_stated_in_a_larger_view_with_beyond_as_a_class) :-
    Law = split(action, [forward-leaf(c(-1, 0)), left-leaf(r(1))], none),
    law_trees(Law, 7-7, false, outside, Pairs),
    length(Pairs, 49),
    memberchk(4-T4, Pairs),                                 % top row: beyond under forward
    T4 == split(action, [forward-leaf(class(outside)), left-leaf(copy(22))], none),
    law_trees(Law, 7-7, false, none, Pairs0),
    \+ memberchk(4-_, Pairs0).                              % no beyond class: no tree

test(law_cells_checks_every_instance_and_induces_beyond, [cleanup(cleanup(t_law))]) :-
    % 3x3 view, no wrap, one action `up`: every cell takes the label of the cell above
    % it (a translation c(-1, 0)); the top row shows `out`, but cell 2 once shows `a`
    cleanup(t_law),
    new_model(t_law, 3, 3, [up], [a, b, out], [], @(false), _{}),
    forall(member(P-N, [ [a,b,a, b,b,a, a,a,b]-[out,out,out, a,b,a, b,b,a],
                         [b,a,b, a,b,b, b,a,a]-[out,a,out, b,a,b, a,b,b] ]),
           experience:add_transition(t_law, P, up, N, _)),
    law_cells(t_law, leaf(c(-1, 0)), 3-3, false, [1, 2, 3, 4, 5, 6, 7, 8, 9], Pairs),
    pairs_keys(Pairs, Cells),
    Cells == [1, 3, 4, 5, 6, 7, 8, 9],                      % cell 2 is not `out` twice
    memberchk(1-T1, Pairs), T1 == leaf(class(out)),
    memberchk(7-T7, Pairs), T7 == leaf(copy(4)).

test(unreached_leaf_states_the_copy_not_a_class, [cleanup(cleanup(t_unr))]) :-
    % 3x3 view, no wrap, agent cell 5, one action `go` that changes nothing. The law's
    % leaf where the cell ahead of the agent (cell 2) is `a` reads "becomes k" first
    % (one sampled cell's guess for a value its data never showed), then "keeps its
    % label"; no stored instance has cell 2 `a`. Cell 1 takes the copy there: the class,
    % holding vacuously, would say every cell becomes k when the cell ahead is `a`.
    cleanup(t_unr),
    new_model(t_unr, 3, 3, [go], [a, b, k], [], @(false), _{}),
    forall(member(P, [ [a,b,a, b,b,a, a,a,b], [b,b,b, a,b,b, b,a,a] ]),
           experience:add_transition(t_unr, P, go, P, _)),
    Law = split(a(-1, 0), [a-leaf(alts([class(k), c(0, 0)])),
                           b-leaf(alts([c(0, 0)]))], none),
    action_law_cells(t_unr, [go-[Law]], 3-3, false, [1, 3], Pairs),
    memberchk(1-T1, Pairs),
    assertion(\+ sub_term(class(k), T1)),
    assertion(sub_term(leaf(copy(1)), T1)).

:- end_tests(law_forms).

%   The law memo (tree_relative, LAW MEMO): what an update asks after more instances
%   came must be what a memo made afresh gives.
:- begin_tests(law_memo).

test(memo_brought_up_to_date_is_a_fresh_one, [cleanup(cleanup(t_memo))]) :-
    % 3x3 view, no wrap, one action `up`: every cell takes the label of the cell above
    % it, the top row `out` but cell 2 `a` at the second instance; the law tests the
    % cell ahead of the agent (cell 2), `b` at both instances (the leaf for `a` no
    % instance reaches). Cell 2 holds for the first (`out` beyond the view), not both.
    cleanup(t_memo),
    new_model(t_memo, 3, 3, [up], [a, b, out], [], @(false), _{}),
    Law = split(a(-1, 0), [a-leaf(alts([c(0, 0), c(-1, 0)])),
                           b-leaf(alts([c(-1, 0), c(0, 0)]))], none),
    Cells = [1, 2, 3, 4, 5, 6, 7, 8, 9],
    experience:add_transition(t_memo, [a,b,a, b,b,a, a,a,b], up,
                              [out,out,out, a,b,a, b,b,a], _),
    action_law_cells(t_memo, [up-[Law]], 3-3, false, Cells, Pairs1),
    experience:add_transition(t_memo, [b,b,b, a,b,b, b,a,a], up,
                              [out,a,out, b,b,b, a,b,b], _),
    action_law_cells(t_memo, [up-[Law]], 3-3, false, [4, 5], Pairs2a),
    action_law_cells(t_memo, [up-[Law]], 3-3, false, Cells, Pairs2),
    tree_relative:forget_law_memo(t_memo),
    action_law_cells(t_memo, [up-[Law]], 3-3, false, Cells, Fresh),
    assertion(Pairs2 == Fresh),
    assertion(Pairs1 \== Pairs2),
    assertion(memberchk(2-_, Pairs1)),
    assertion(\+ memberchk(2-_, Pairs2)),
    pairs_keys(Pairs2a, Keys2a),
    assertion(Keys2a == [4, 5]).

test(memo_forgotten_with_the_experience, [cleanup(cleanup(t_memo2))]) :-
    % as above, one law "takes the label of the cell above": the first store's two
    % instances part on cell 2 (`out`, then `a`), the next store's two (as many) agree
    % on `a`. The memo of the first store (its generation) is not read for the next.
    cleanup(t_memo2),
    new_model(t_memo2, 3, 3, [up], [a, b, out], [], @(false), _{}),
    Cells = [1, 2, 3, 4, 5, 6, 7, 8, 9],
    Law = leaf(alts([c(-1, 0)])),
    forall(member(P-N, [ [a,b,a, b,b,a, a,a,b]-[out,out,out, a,b,a, b,b,a],
                         [b,a,b, a,b,b, b,a,a]-[out,a,out, b,a,b, a,b,b] ]),
           experience:add_transition(t_memo2, P, up, N, _)),
    action_law_cells(t_memo2, [up-[Law]], 3-3, false, Cells, Pairs1),
    clear_experience(t_memo2),
    forall(member(P-N, [ [b,a,b, a,b,b, b,a,a]-[out,a,out, b,a,b, a,b,b],
                         [a,b,a, b,b,a, a,a,b]-[out,a,out, a,b,a, b,b,a] ]),
           experience:add_transition(t_memo2, P, up, N, _)),
    action_law_cells(t_memo2, [up-[Law]], 3-3, false, Cells, Pairs2),
    assertion(\+ memberchk(2-_, Pairs1)),
    assertion(memberchk(2-split(action, [up-leaf(class(a))], none), Pairs2)).

:- end_tests(law_memo).
