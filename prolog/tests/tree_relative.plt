:- use_module('../experience').
:- use_module('../tree').
:- use_module('../tree_relative').
:- use_module('../lead1_api', [new_model/8]).
:- use_module(library(lists)).
:- use_module(library(random)).

cleanup(M) :- clear_experience(M), clear_model(M).

%   A 5x5 view that does not wrap, the agent at cell 13. Cells 3 (two ahead) and 8 (the
%   cell in front) always hold the same label; the agent's cell becomes x where the cell
%   in front is a, else keeps y; every other cell keeps its label. Both cells split the
%   agent's cell's instances alike (the same utility); the lower index is cell 3.
proxy_world(M) :-
    cleanup(M),
    new_model(M, 5, 5, [go], [a, b, x, y], [], false, []),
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
