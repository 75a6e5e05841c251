/*  LEAD1 world-model learner: a model's trees read as laws, one action at a time.
*/
:- module(tree_laws,
          [ action_laws/3               % +Model, +Action, -Laws
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(error)).
:- use_module('../vocabulary').
:- use_module(tree, [model_tree/3]).
:- use_module(tree_relative, [relative_tree/6]).

/** <module> The readable laws of a model: what `lead1 rules show` and `rules diff` read

For one action, every cell's tree is first *restricted* to the action (restrict/3): the
action's branch taken at every action split, and a split on a cell J whose branches
then all compute the same is dropped; under the branch where J holds V, a leaf
"becomes V" is "takes the label of J" (the two are the same there, and the second is
what other cells share). The restricted tree is then read relative to the agent and
the cell by the learner's own relative_tree/6 (tree_relative.pl), in both readings of
its tests: relative to the agent (`a(DR, DC)`) and relative to the cell itself (the
reading of a copy). Python (lead1/model/laws.py) groups cells by these readings and
words them; it computes none of them.

The forms cross the janus bridge as nested lists (no compounds):

    ["class", L]  ["none"]  ["copy", Ref]  ["split", Ref, [[V, T], ...], T]

with Ref `["A", DR, DC]` (offset from the agent's cell), `["C", DR, DC]` (offset from
the cell), `["R", K, 0]` (the cell's position K quarter turns about the agent), `["T",
J, 0]` (attribute cell J); in the absolute form Ref is a cell number J. Each cell's
legend pairs every Ref of its readings with the absolute cell it stands for, so that
the words can name cell numbers without computing them.
*/

:- det(action_laws/3).

%!  action_laws(+Model, +Action, -Laws:list) is det.
%
%   Laws is `[[Cell, Absolute, AgentReading, CellReading, Legend], ...]` for every cell of
%   Model (the grid's, then the attributes'), in cell order: the cell's tree restricted to
%   Action in the absolute form, its two relative readings, and the legend `[[Ref, J],
%   ...]`. A cell without a tree has `["none"]` in all three.
action_laws(Model, Action, Laws) :-
    model_vocabulary(Model, V),
    vocab_height(V, H), vocab_width(V, W), vocab_wraps(V, Wraps),
    vocab_attributes(V, Ats),
    length(Ats, K),
    N is H * W + K,
    numlist(1, N, Cells),
    maplist(cell_law(Model, Action, H-W, Wraps), Cells, Laws).

cell_law(Model, Action, Shape, Wraps, C, [C, Abs, Agent, Cell, Legend]) :-
    (   model_tree(Model, C, T0)
    ->  restrict(T0, Action, R)
    ;   R = none
    ),
    % map_tree/4 indexes on its closures: once/1 drops the walk's choice points
    once(relative_tree(R, C, Shape, Wraps, agent, RA)),
    once(relative_tree(R, C, Shape, Wraps, cell, RC)),
    Shape = H-W,
    G is H * W,
    absolute_form(R, Abs),
    relative_form(RA, G-C, Agent),
    relative_form(RC, G-C, Cell),
    findall([Ref, J], ( legend(R, RA, G, Ref, J) ; legend(R, RC, G, Ref, J) ), Legend0),
    sort(Legend0, Legend).

%!  restrict(+Tree, +Action, -Restricted) is det.
%
%   Restricted is what Tree computes after Action, without action splits (`none` where
%   it predicts nothing).
restrict(none, _, R) => R = none.
restrict(leaf(class(L)), _, R) => R = leaf(class(L)).
restrict(leaf(copy(J)), _, R) => R = leaf(copy(J)).
restrict(split(action, Bs, O), A, R) =>
    (   memberchk(A-S, Bs)
    ->  restrict(S, A, R)
    ;   restrict(O, A, R)
    ).
restrict(split(cell(J), Bs0, O0), A, R) =>
    maplist(restrict_branch(J, A), Bs0, Bs),
    restrict(O0, A, O),
    pairs_values_(Bs, Subs),
    sort([O|Subs], Distinct),
    (   Distinct = [Only]
    ->  R = Only                       % the test does not matter after this action
    ;   R = split(cell(J), Bs, O)
    ).

% under the branch where J holds V, "becomes V" is "takes the label of J"
restrict_branch(J, A, V-S0, V-S) :-
    restrict(S0, A, S1),
    (   S1 == leaf(class(V)) -> S = leaf(copy(J)) ; S = S1 ).

pairs_values_([], []).
pairs_values_([_-S|Ps], [S|Ss]) :- pairs_values_(Ps, Ss).

absolute_form(none, F) => F = [none].
absolute_form(leaf(class(L)), F) => F = [class, L].
absolute_form(leaf(copy(J)), F) => F = [copy, J].
absolute_form(split(cell(J), Bs, O), F) =>
    maplist([V-S, [V, FS]]>>absolute_form(S, FS), Bs, FBs),
    absolute_form(O, FO),
    F = [split, J, FBs, FO].

%   relative_form(+Rel, +G-Cell, -Form): a copy of the cell itself (an attribute's
%   x(K) included) is ["copy", ["C", 0, 0]]: it keeps its label
relative_form(none, _, F) => F = [none].
relative_form(leaf(none), _, F) => F = [none].
relative_form(leaf(class(L)), _, F) => F = [class, L].
relative_form(leaf(x(K)), G-C, F), C =:= G + K => F = [copy, ['C', 0, 0]].
relative_form(leaf(Ref), G-_, F) => ref_form(Ref, G, RF), F = [copy, RF].
relative_form(split(Ref, Bs, O), GC, F) =>
    GC = G-_,
    ref_form(Ref, G, RF),
    maplist(relative_branch(GC), Bs, FBs),
    relative_form(O, GC, FO),
    F = [split, RF, FBs, FO].

relative_branch(GC, V-S, [V, FS]) :-
    relative_form(S, GC, FS).

ref_form(a(DR, DC), _, F) => F = ['A', DR, DC].
ref_form(c(DR, DC), _, F) => F = ['C', DR, DC].
ref_form(r(K), _, F) => F = ['R', K, 0].
ref_form(x(K), G, F) => J is G + K, F = ['T', J, 0].

%   legend(+Absolute, +Relative, +G, -Ref, -J): the two forms have one shape; each
%   relative reference stands for the absolute cell at the same place
legend(leaf(copy(J)), leaf(Ref), G, RF, J) :-
    Ref \= class(_),
    ref_form(Ref, G, RF).
legend(split(cell(J), _, _), split(Ref, _, _), G, RF, J) :-
    ref_form(Ref, G, RF).
legend(split(_, Bs, _), split(_, RBs, _), G, RF, J) :-
    member(V-S, Bs), memberchk(V-RS, RBs),
    legend(S, RS, G, RF, J).
legend(split(_, _, O), split(_, _, RO), G, RF, J) :-
    O \== none,
    legend(O, RO, G, RF, J).
