%  LEAD1 world model golden: learned action definitions, as plain Prolog.
%
%  View: 3 rows x 3 columns; cells 1..9 row by row (cell 1 top left);
%  the agent's cell is 5.
%  next(Cell, Action, Percept, Label): after Action in Percept (a list of 9
%  labels), Cell shows Label; it fails where the model has no prediction.
%  Each clause is one root-to-leaf path of the cell's decision tree;
%  5 of 9 cells have a tree.
%
%  Plain SWI-Prolog, nothing else needed:
%      ?- consult('this-file.pl').
%      ?- next(5, right, Percept, Label).          % one cell
%      ?- findall(C-L, next(C, right, Percept, L), Next).   % the whole percept
%      ?- listing(next/4).
%  Written by lead1 (lead1 rules show/diff read it); lead1 checks it on load.

shape(3, 3).
actions([up, down, left, right]).
labels([ground, sand, flower, tree, rock, water, wall, agent]).
attributes([]).
wraps(true).

% cell 1 (row 1, column 1)
next(1, left, P, L) :-
    nth1(2, P, L).
next(1, right, P, L) :-
    nth1(5, P, rock),
    nth1(1, P, L).
next(1, right, P, L) :-
    nth1(5, P, tree),
    nth1(1, P, L).
next(1, right, P, L) :-
    nth1(5, P, V1),
    \+ memberchk(V1, [rock, tree]),
    nth1(3, P, L).
next(1, A, _, ground) :-
    member(A, [down, up]).

% cell 2 (row 1, column 2)
next(2, _, _, sand).

% cell 3 (row 1, column 3)
next(3, A, P, rock) :-
    nth1(4, P, rock),
    A = up.
next(3, A, P, L) :-
    nth1(4, P, rock),
    member(A, [down, left, right]),
    nth1(7, P, L).

% cell 4 (row 2, column 1)
next(4, down, _, rock).
next(4, A, _, water) :-
    member(A, [left, right, up]).

% cell 9 (row 3, column 3)
next(9, _, P, L) :-
    nth1(6, P, water),
    nth1(9, P, L).
next(9, _, P, flower) :-
    nth1(6, P, V1),
    \+ memberchk(V1, [water]),
    nth1(8, P, flower).
next(9, _, P, sand) :-
    nth1(6, P, V1),
    \+ memberchk(V1, [water]),
    nth1(8, P, sand).
