:- module(vocabulary,
          [ set_model_vocabulary/2,     % +Model, +Vocabulary
            model_vocabulary/2,         % ?Model, -Vocabulary
            set_model_shape/3,          % +Model, +H, +W
            model_shape/3,              % ?Model, ?H, ?W
            model_actions/2,            % +Model, -Actions
            model_percept_size/2,       % +Model, -N
            clear_model_vocabulary/1,   % +Model
            paper_vocabulary/3,         % +H, +W, -Vocabulary
            paper_actions/1,            % -Actions
            paper_labels/1,             % -Labels
            make_vocab/2,               % +Fields, -Vocabulary
            is_vocab/1,                 % @Term
            vocab_height/2,             % +Vocabulary, -H
            vocab_width/2,              % +Vocabulary, -W
            vocab_actions/2,            % +Vocabulary, -Actions
            vocab_labels/2,             % +Vocabulary, -Labels
            vocab_attributes/2,         % +Vocabulary, -Attributes
            vocab_wraps/2,              % +Vocabulary, -Wraps
            set_actions_of_vocab/3,     % +Actions, +Vocabulary0, -Vocabulary
            set_labels_of_vocab/3,      % +Labels, +Vocabulary0, -Vocabulary
            set_attributes_of_vocab/3   % +Attributes, +Vocabulary0, -Vocabulary
          ]).
:- use_module(library(error)).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(record)).

/** <module> The one store of a model's shape and vocabulary

A model's percepts are the H x W cells of its view, row by row, then one value per named
attribute (e.g. what the agent carries): in Prolog and in model files, attribute K is cell
H*W + K. Its actions are names in the environment's order; its labels are the labels it
knows; `wraps` says whether the view wraps around its edges (a torus seen egocentrically),
which only decides how offsets are worded. The record:

    vocab(Height, Width, Actions, Labels, Attributes, Wraps)

Every other module (the model file, the goal test, the planner) reads a model's shape and
vocabulary from here; nothing else stores them. The paper's worlds are one vocabulary among
others: paper_vocabulary/3.
*/

:- record vocab(height:nonneg, width:nonneg,
                actions:list(atom), labels:list(atom), attributes:list(atom),
                wraps:boolean).

:- det(set_model_vocabulary/2).
:- det(model_vocabulary/2).
:- det(set_model_shape/3).
:- det(model_actions/2).
:- det(model_percept_size/2).
:- det(clear_model_vocabulary/1).
:- det(paper_vocabulary/3).

:- dynamic vocabulary_/2.               % Model, vocab record

%!  paper_actions(-Actions:list(atom)) is det.
%!  paper_labels(-Labels:list(atom)) is det.
%
%   The paper's four moves in the order its agents use, and its eight labels (six world
%   labels, `wall` beyond a bounded world's edge, `agent` in an allocentric view).
paper_actions([up, down, left, right]).
paper_labels([ground, sand, flower, tree, rock, water, wall, agent]).

%!  paper_vocabulary(+H, +W, -Vocabulary) is det.
%
%   The vocabulary of the paper's worlds for an H x W view: its actions and labels, no
%   attribute, a wrapping view.
paper_vocabulary(H, W, V) :-
    paper_actions(As),
    paper_labels(Ls),
    make_vocab([height(H), width(W), actions(As), labels(Ls), attributes([]),
                wraps(true)], V).

%!  set_model_vocabulary(+Model, +Vocabulary) is det.
%
%   Make Vocabulary (a vocab/6 record) Model's, replacing any earlier one. Raises a type
%   or domain error for a malformed record, duplicate names or no action.
set_model_vocabulary(Model, V) :-
    must_be(atom, Model),
    (   is_vocab(V)
    ->  true
    ;   type_error(lead1_vocabulary, V)
    ),
    vocab_actions(V, As),
    vocab_labels(V, Ls),
    vocab_attributes(V, Ats),
    (   As == []
    ->  domain_error(non_empty_actions, As)
    ;   true
    ),
    maplist(no_duplicates, [actions-As, labels-Ls, attributes-Ats]),
    retractall(vocabulary_(Model, _)),
    assertz(vocabulary_(Model, V)).

no_duplicates(What-List) :-
    (   sort(List, Set), length(Set, N), length(List, N)
    ->  true
    ;   domain_error(What, List)
    ).

%!  model_vocabulary(+Model, -Vocabulary) is det.
%
%   Model's vocabulary; an existence error if none was set.
model_vocabulary(Model, V) :-
    (   vocabulary_(Model, V0)
    ->  V = V0
    ;   throw(error(existence_error(model_vocabulary, Model),
                    context(vocabulary:model_vocabulary/2,
                            'the shape and vocabulary of the model are not known')))
    ).

%!  set_model_shape(+Model, +H:positive_integer, +W:positive_integer) is det.
%
%   Give Model an H x W view, keeping the rest of its vocabulary; a model without one gets
%   the paper's vocabulary (paper_vocabulary/3).
set_model_shape(Model, H, W) :-
    must_be(atom, Model),
    must_be(positive_integer, H),
    must_be(positive_integer, W),
    (   vocabulary_(Model, V0)
    ->  set_height_of_vocab(H, V0, V1),
        set_width_of_vocab(W, V1, V)
    ;   paper_vocabulary(H, W, V)
    ),
    set_model_vocabulary(Model, V).

%!  model_shape(?Model, ?H, ?W) is nondet.
%
%   The view shape (rows, columns) of Model.
model_shape(Model, H, W) :-
    vocabulary_(Model, V),
    vocab_height(V, H),
    vocab_width(V, W).

%!  model_actions(+Model, -Actions:list(atom)) is det.
%
%   Model's actions in its environment's order; the paper's four for a model without a
%   vocabulary (e.g. a hand-made one in a test).
model_actions(Model, As) :-
    (   vocabulary_(Model, V)
    ->  vocab_actions(V, As)
    ;   paper_actions(As)
    ).

%!  model_percept_size(+Model, -N:integer) is det.
%
%   The values in one of Model's percepts: H*W cells and its attributes.
model_percept_size(Model, N) :-
    model_vocabulary(Model, V),
    vocab_height(V, H),
    vocab_width(V, W),
    vocab_attributes(V, Ats),
    length(Ats, K),
    N is H*W + K.

%!  clear_model_vocabulary(+Model) is det.
%
%   Forget Model's vocabulary.
clear_model_vocabulary(Model) :-
    retractall(vocabulary_(Model, _)).
