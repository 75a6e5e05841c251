/*  LEAD1 world-model learner: laws relative to the agent and the cell, across view sizes.
*/
:- module(tree_relative,
          [ relative_law/5,             % +Pairs, +Shape, +Wraps, -Law, -Shared
            law_trees/4,                % +Law, +Shape, +Wraps, -Pairs
            transfer_trees/5            % +Pairs, +FromShape, +Wraps, +ToShape, -ToPairs
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(error)).

/** <module> A model's law, stated relative to the agent and the cell, in any view size

A tree names absolute cells of one view shape (H, W), the agent's cell at (H//2, W//2).
Read relative to the agent and the cell, many cells' trees are one law (what `lead1
rules show` states once): a test on cell J is a test on the cell at J's offset from the
agent, a(DR, DC); a copy of cell J is a copy of the cell at J's offset from the target
cell, c(DR, DC) (on a wrapping view the shortest offset). relative_law/5 finds the law
most cells of a model share; law_trees/4 states it for every cell of a view of another
shape, as ordinary trees (the model-file contract: next/4 answers per cell). A cell whose
law would read a cell outside the view (in a view that does not wrap) gets no tree.
This is how a 5x5 torus model predicts in 7x7 and 9x9 worlds.
*/

%!  relative_law(+Pairs, +Shape, +Wraps, -Law, -Shared) is semidet.
%
%   Law is the relative form shared by the most trees of the Cell-Tree Pairs of a model
%   of view Shape = H-W (Wraps true for a torus view); Shared the cells that have it.
%   Fails for no trees.
relative_law(Pairs, H-W, Wraps, Law, Shared) :-
    Pairs \== [],
    findall(L-C, ( member(C-T, Pairs), relative(T, C, H-W, Wraps, L) ), LCs),
    msort(LCs, Sorted),
    group_pairs_by_key(Sorted, Groups),
    foldl(largest, Groups, none, Law-Shared).

largest(L-Cs, none, L-Cs) :- !.
largest(L-Cs, L0-Cs0, Best) :-
    length(Cs, N), length(Cs0, N0),
    ( N > N0 -> Best = L-Cs ; Best = L0-Cs0 ).

relative(leaf(L0), C, Shape, Wraps, leaf(L)) :-
    rel_leaf(L0, C, Shape, Wraps, L).
relative(split(A0, Bs0, O0), C, Shape, Wraps, split(A, Bs, O)) :-
    (   A0 = cell(J) -> agent_offset(J, Shape, DR-DC), A = a(DR, DC) ; A = A0 ),
    maplist(rel_branch(C, Shape, Wraps), Bs0, Bs),
    (   O0 == none -> O = none ; relative(O0, C, Shape, Wraps, O) ).

rel_branch(C, Shape, Wraps, V-S0, V-S) :-
    relative(S0, C, Shape, Wraps, S).

rel_leaf(class(K), _, _, _, class(K)).
rel_leaf(copy(J), C, H-W, Wraps, c(DR, DC)) :-
    pos(J, W, RJ, KJ), pos(C, W, RC, KC),
    DR0 is RJ - RC, DC0 is KJ - KC,
    (   Wraps == true
    ->  shortest(DR0, H, DR), shortest(DC0, W, DC)
    ;   DR = DR0, DC = DC0
    ).

shortest(D0, N, D) :-
    D1 is D0 mod N,
    ( D1 > N // 2 -> D is D1 - N ; D = D1 ).

agent_offset(J, H-W, DR-DC) :-
    pos(J, W, R, K),
    DR is R - H // 2, DC is K - W // 2.

pos(J, W, R, K) :- R is (J - 1) // W, K is (J - 1) mod W.

%!  law_trees(+Law, +Shape, +Wraps, -Pairs) is det.
%
%   The Cell-Tree pairs of Law stated for every cell of a view of Shape = H-W; a cell
%   where the law reads outside a view that does not wrap has no pair.
law_trees(Law, H-W, Wraps, Pairs) :-
    N is H * W,
    findall(C-T, ( between(1, N, C), absolute(Law, C, H-W, Wraps, T) ), Pairs).

absolute(leaf(L0), C, Shape, Wraps, leaf(L)) :-
    abs_leaf(L0, C, Shape, Wraps, L).
absolute(split(A0, Bs0, O0), C, Shape, Wraps, split(A, Bs, O)) :-
    (   A0 = a(DR, DC)
    ->  H-W = Shape,
        R is H // 2 + DR, K is W // 2 + DC,
        in_view(R, K, Shape), J is R * W + K + 1, A = cell(J)
    ;   A = A0
    ),
    maplist(abs_branch(C, Shape, Wraps), Bs0, Bs),
    (   O0 == none -> O = none ; absolute(O0, C, Shape, Wraps, O) ).

abs_branch(C, Shape, Wraps, V-S0, V-S) :-
    absolute(S0, C, Shape, Wraps, S).

abs_leaf(class(K), _, _, _, class(K)).
abs_leaf(c(DR, DC), C, H-W, Wraps, copy(J)) :-
    pos(C, W, RC, KC),
    R0 is RC + DR, K0 is KC + DC,
    (   Wraps == true
    ->  R is R0 mod H, K is K0 mod W
    ;   R = R0, K = K0, in_view(R, K, H-W)
    ),
    J is R * W + K + 1.

in_view(R, K, H-W) :- R >= 0, R < H, K >= 0, K < W.

%!  transfer_trees(+Pairs, +FromShape, +Wraps, +ToShape, -ToPairs) is det.
%
%   The trees of a model of view FromShape (H-W) for a view of ToShape: its most shared
%   relative law (relative_law/5) stated for every cell of ToShape. Raises
%   domain_error(relative_model, ...) unless that law is shared by at least half the
%   model's cells (its laws are not relative: its cells do not correspond across sizes).
transfer_trees(Pairs, From, Wraps, To, ToPairs) :-
    length(Pairs, NT),
    From = H-W, NCells is H * W,
    (   relative_law(Pairs, From, Wraps, Law, Shared)
    ->  length(Shared, NS)
    ;   NS = 0
    ),
    (   2 * NS >= NCells
    ->  law_trees(Law, To, Wraps, ToPairs)
    ;   format(atom(Why), 'only ~d of its ~d cells (~d with a tree) share one relative law',
               [NS, NCells, NT]),
        domain_error(relative_model, Why)
    ).
