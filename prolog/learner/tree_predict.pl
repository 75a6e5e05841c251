/*  LEAD1 world-model learner: walking a learned tree.
*/
:- module(tree_predict,
          [ tree_prediction/4,          % +Tree, +Percept:compound, +Action, -Label
            tree_depth/2,               % +Tree, -Depth
            tree_leaves/2               % +Tree, -Count
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(yall)).

/** <module> Prediction: a tree on a percept

A learned tree (its terms are described in tree.pl's header) predicts one cell's next
label from a percept and an action. tree:predict_percept/4 and its siblings apply a
model's trees (owned by tree) with tree_prediction/4; plan.pl compiles the same walk into
clauses. See docs/reconstruction.md#the-learner.
*/

%!  tree_prediction(+Tree, +Percept:compound, +Action:atom, -Label) is det.
%
%   Walk Tree on a percept given as a compound (arg J = cell J): the leaf's label, or
%   `unknown` for a value with neither a branch nor an `other` branch.
tree_prediction(leaf(L), P, _, V) :-
    leaf_value(L, P, V).
tree_prediction(split(Attr, Bs, O), P, A, V) :-
    (   Attr = cell(J) -> arg(J, P, X) ; X = A ),
    (   memberchk(X-Sub, Bs)
    ->  tree_prediction(Sub, P, A, V)
    ;   O == none
    ->  V = unknown
    ;   tree_prediction(O, P, A, V)
    ).

leaf_value(class(K), _, K).
leaf_value(copy(J), P, V) :- arg(J, P, V).

%!  tree_depth(+Tree, -Depth:integer) is det.
%
%   The number of tests on Tree's longest path (0 for a leaf).
tree_depth(leaf(_), 0).
tree_depth(split(_, Bs, O), D) :-
    pairs_values(Bs, Ts0),
    (   O == none -> Ts = Ts0 ; Ts = [O|Ts0] ),
    maplist(tree_depth, Ts, Ds),
    max_list([0|Ds], D0),
    D is D0 + 1.

%!  tree_leaves(+Tree, -Count:integer) is det.
%
%   The number of leaves of Tree.
tree_leaves(leaf(_), 1).
tree_leaves(split(_, Bs, O), N) :-
    foldl([_-T, N0, N1]>>(tree_leaves(T, L), N1 is N0 + L), Bs, 0, NB),
    (   O == none -> N = NB ; tree_leaves(O, NO), N is NB + NO ).
