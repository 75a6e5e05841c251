/*  plunit tests of the vocabulary module: the one store of a model's shape and vocabulary.
    Run: swipl -g run_tests -t halt prolog/tests/vocabulary.plt
*/
:- use_module(library(plunit)).
:- use_module('../vocabulary').

:- begin_tests(vocabulary).

test(set_and_read) :-
    make_vocab([height(2), width(3), actions([left, forward]), labels([empty, wall]),
                attributes([carrying]), wraps(false)], V),
    set_model_vocabulary(v1, V),
    model_vocabulary(v1, V1),
    assertion(V1 == V),
    assertion(model_shape(v1, 2, 3)),
    model_actions(v1, As),
    assertion(As == [left, forward]),
    model_percept_size(v1, N),
    assertion(N == 7).

test(shape_keeps_the_rest) :-
    make_vocab([height(2), width(3), actions([left, forward]), labels([empty]),
                attributes([]), wraps(false)], V),
    set_model_vocabulary(v2, V),
    set_model_shape(v2, 5, 5),
    model_vocabulary(v2, V2),
    vocab_actions(V2, As),
    assertion(As == [left, forward]),
    assertion(model_shape(v2, 5, 5)).

test(shape_alone_is_the_paper_vocabulary) :-
    clear_model_vocabulary(v3),
    set_model_shape(v3, 3, 3),
    model_vocabulary(v3, V),
    paper_vocabulary(3, 3, P),
    assertion(V == P).

test(no_vocabulary, [error(existence_error(model_vocabulary, v4), _)]) :-
    clear_model_vocabulary(v4),
    model_vocabulary(v4, _).

test(default_actions_without_vocabulary, As == [up, down, left, right]) :-
    clear_model_vocabulary(v5),
    model_actions(v5, As).

test(duplicate_actions, [error(domain_error(actions, [a, a]))]) :-
    make_vocab([height(1), width(1), actions([a, a]), labels([]), attributes([]),
                wraps(false)], V),
    set_model_vocabulary(v6, V).

test(no_action, [error(domain_error(non_empty_actions, []))]) :-
    make_vocab([height(1), width(1), actions([]), labels([]), attributes([]),
                wraps(false)], V),
    set_model_vocabulary(v7, V).

:- end_tests(vocabulary).
