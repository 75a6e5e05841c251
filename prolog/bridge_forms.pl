:- module(bridge_forms,
          [ model_tree_list/2,          % +Model, -Cells
            put_model_tree_list/2,      % +Model, +Cells
            clear_model_trees/1         % +Model
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(error)).
:- use_module(library(yall)).
:- use_module(learner/tree, []).

/** <module> The form a model's trees take across the janus bridge

janus returns lists, atoms and numbers to Python, never compounds: a tree crosses as
nested lists (model_tree_list/2, put_model_tree_list/2). (Learner options cross as one
dict, read by option/2,3 where they are used.)
*/

:- det(model_tree_list/2).
:- det(put_model_tree_list/2).
:- det(clear_model_trees/1).

%!  clear_model_trees(+Model) is det.
%
%   Remove every tree of Model, and what the tree module derived from them (options,
%   statistics, memo); the experience stays.
clear_model_trees(Model) :-
    tree:clear_model(Model).

%!  model_tree_list(+Model, -Cells:list) is det.
%
%   Every tree of Model as nested lists that cross the janus bridge (no compounds):
%   `[[Cell, T], ...]` sorted by cell, with T one of `[class, Label]`, `[copy, J]`,
%   `[split, action, 0, Branches, Other]`, `[split, cell, J, Branches, Other]`,
%   Branches `[[Value, T], ...]` and Other `none` or a T.
model_tree_list(Model, Cells) :-
    findall(Cell-Tree, tree:model_tree(Model, Cell, Tree), Pairs0),
    keysort(Pairs0, Pairs),
    maplist([C-T, [C, L]]>>tree_list(T, L), Pairs, Cells).

%!  put_model_tree_list(+Model, +Cells:list) is det.
%
%   Make the trees in Cells (the form model_tree_list/2 gives) Model's trees, replacing
%   all its old ones (tree:set_model_trees/2). For tools and tests that build trees by hand.
put_model_tree_list(Model, Cells) :-
    must_be(atom, Model),
    maplist([[C, L], C-T]>>(must_be(positive_integer, C), list_tree(L, T)), Cells, Pairs),
    tree:set_model_trees(Model, Pairs).

list_tree([class, Label], leaf(class(Label))) :- !,
    must_be(atom, Label).
list_tree([copy, J], leaf(copy(J))) :- !,
    must_be(positive_integer, J).
list_tree([split, Kind, Index, Bs, O], split(Attr, Branches, Other)) :- !,
    attr_kind(Attr, Kind, Index),
    maplist([[V, L], V-T]>>list_tree(L, T), Bs, Branches0),
    msort(Branches0, Branches),
    (   O == none
    ->  Other = none
    ;   list_tree(O, Other)
    ).
list_tree(L, _) :-
    type_error(lead1_tree_list, L).

tree_list(leaf(class(Label)), [class, Label]).
tree_list(leaf(copy(J)), [copy, J]).
tree_list(split(Attr, Branches, Other), [split, Kind, Index, Bs, O]) :-
    attr_kind(Attr, Kind, Index),
    maplist([V-T, [V, L]]>>tree_list(T, L), Branches, Bs),
    (   Other == none
    ->  O = none
    ;   tree_list(Other, O)
    ).

attr_kind(action, action, 0).
attr_kind(cell(J), cell, J).
