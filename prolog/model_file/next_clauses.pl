:- module(next_clauses,
          [ tree_next_clauses/4,        % +Cell, +Tree, +Actions, -Clauses
            next_clause_path/3,         % +Ctx, +Line-Clause, -Cell-(Line-Path)
            paths_tree/3,               % +File, +Cell-Paths, -Cell-Tree
            check_label/3,              % +Ctx, +Line, +Label
            reserved_label/1            % ?Label
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(prolog_code), [comma_list/2]).
:- use_module(library(occurs), [occurrences_of_var/3]).
:- use_module(errors, [model_error/3, model_error/4, term_text/2]).
:- use_module(scan, [max_nesting/1]).

/** <module> Model files: a decision tree as next/4 clauses, and back

A cell's tree (learner/tree.pl: `leaf(class(L))`, `leaf(copy(J))`,
`split(action|cell(J), Branches, none|Other)`) is written as one next/4 clause per
root-to-leaf path. A test on the action at the root is the head's action argument;
every other test is a body goal, in the path's order:

    nth1(J, P, v)                            percept cell J is v
    nth1(J, P, V1), \+ memberchk(V1, Vs)     percept cell J is none of Vs (the other branch)
    A=a                                      the action is a (tested below the root)
    member(A, As)                            the action is one of As (the other branch: the
                                             model's actions not tested, in standard order)

and a leaf is the head's label (a class) or a last goal nth1(K, P, L) (copy cell K).
Clauses are built as terms (bodies by comma_list/2) and written by the caller with
portray_clause/3, so every atom is quoted as writeq quotes it: an action or label that
is an operator (`-`, `:-`, `dynamic`) or holds control characters reads back as itself.

Reading goes the other way: next_clause_path/3 turns a clause read as a term into the
path it encodes, checked against the file's vocabulary (a context
`ctx(File, Cells, SortedActions, Labels, Actions)`), and paths_tree/3 rebuilds the one
tree whose paths they are, or names the line where the paths disagree.
*/

%!  reserved_label(?Label) is semidet.
%
%   A label no model may have: `unknown` stands for "no prediction" across the bridge.
reserved_label(unknown).

                 /*******************************
                 *        TREE -> CLAUSES       *
                 *******************************/

%!  tree_next_clauses(+Cell, +Tree, +Actions:list, -Clauses:list) is det.
%
%   Tree's paths as next/4 clauses, each `Clause-Bindings` with Bindings the
%   `Name=Var` list for portray_clause/3's variable_names (P the percept, A the action,
%   L the label, V1, V2, ... values of cells; a variable used once is written `_`).
%   Actions: the model's actions in standard order.
tree_next_clauses(Cell, Tree, Actions, Clauses) :-
    findall(C, ( tree_path(Tree, Tests, Leaf),
                 path_clause(Actions, Cell, Tests, Leaf, C) ), Clauses).

%   tree_path(+Tree, -Tests, -Leaf): one root-to-leaf path, in order; Tests are
%   eq(Attr, V) or other(Attr, Excluded).
tree_path(leaf(Leaf), [], Leaf).
tree_path(split(Attr, Branches, Other), [Test|Tests], Leaf) :-
    (   member(V-Sub, Branches),
        Test = eq(Attr, V)
    ;   Other \== none,
        pairs_keys(Branches, Vs),
        Test = other(Attr, Vs),
        Sub = Other
    ),
    tree_path(Sub, Tests, Leaf).

path_clause(Actions, Cell, Tests0, Leaf, Clause-Bindings) :-
    (   Tests0 = [eq(action, A0)|Tests]
    ->  ActArg = A0
    ;   Tests = Tests0,
        ActArg = A
    ),
    foldl(test_goals(Actions, A, P), Tests, GoalLists, 1-[], _-VNames),
    append(GoalLists, Goals0),
    leaf_goals(Leaf, P, LabelArg, LeafGoals),
    append(Goals0, LeafGoals, Goals),
    Head = next(Cell, ActArg, P, LabelArg),
    (   Goals == []
    ->  Clause = Head
    ;   comma_list(Body, Goals),
        Clause = (Head :- Body)
    ),
    Names = ['A'=A, 'P'=P, 'L'=LabelArg|VNames],
    include(used_twice(Clause), Names, Bindings).

used_twice(Clause, _=V) :-
    var(V),
    occurrences_of_var(V, Clause, N),
    N > 1.

%   test_goals(+Actions, ?A, ?P, +Test, -Goals, +N0-Names0, -N-Names): the body goals
%   of one test; Actions are the model's actions in standard order (the other branch of
%   an action test names the rest of them)
test_goals(_, A, _, eq(action, V), [A = V], S, S).
test_goals(Actions, A, _, other(action, Vs), [member(A, Rest)], S, S) :-
    subtract(Actions, Vs, Rest).
test_goals(_, _, P, eq(cell(J), V), [nth1(J, P, V)], S, S).
test_goals(_, _, P, other(cell(J), Vs), [nth1(J, P, X), \+ memberchk(X, Vs)],
           N-Names, N1-[Name=X|Names]) :-
    N1 is N + 1,
    format(atom(Name), 'V~d', [N]).

leaf_goals(class(Label), _, Label, []).
leaf_goals(copy(J), P, L, [nth1(J, P, L)]).

                 /*******************************
                 *        CLAUSES -> TREE       *
                 *******************************/

%!  next_clause_path(+Ctx, +LineClause, -CellPath) is det.
%
%   The path that the next/4 clause `Line-Clause` encodes, as
%   `Cell-(Line-path(Tests, Leaf))`; every cell, action and label checked against Ctx.
%   Raises a model-file error naming the line for anything else.
next_clause_path(Ctx, Line-Clause, Cell-(Line-path(Tests, Leaf))) :-
    Ctx = ctx(File, N, _, _, _),
    (   Clause = (Head :- Body) -> true ; Head = Clause, Body = true ),
    Head = next(Cell, ActArg, P, LabelArg),
    body_goals(Body, File, Line, Goals),
    (   integer(Cell), between(1, N, Cell)
    ->  true
    ;   term_text(Cell, CellText),
        model_error(File, Line, 'cell ~w is not a cell of the percept (1..~d)', [CellText, N])
    ),
    (   var(P)
    ->  true
    ;   model_error(File, Line, 'the percept argument of next/4 must be a variable')
    ),
    (   atom(ActArg)
    ->  check_action(Ctx, Line, ActArg),
        Tests = [eq(action, ActArg)|Tests1],
        A = none
    ;   var(ActArg)
    ->  Tests = Tests1,
        A = ActArg
    ;   model_error(File, Line, 'the action argument must be an action or a variable')
    ),
    (   atom(LabelArg)
    ->  check_label(Ctx, Line, LabelArg),
        Leaf = class(LabelArg),
        CondGoals = Goals
    ;   var(LabelArg),
        append(CondGoals, [Last], Goals),
        nonvar(Last), Last = nth1(K, P1, L1), P1 == P, L1 == LabelArg
    ->  check_cell(Ctx, Line, K),
        Leaf = copy(K)
    ;   model_error(File, Line, 'the clause must end in a label or in nth1(K, P, Label) copying a cell')
    ),
    parse_tests(CondGoals, Ctx, Line, P, A, Tests1).

%   body_goals(+Body, +File, +Line, -Goals): the conditions of a clause body, at most
%   max_nesting/1 of them (a tree is no deeper)
body_goals(Body, File, Line, Goals) :-
    (   var(Body)
    ->  model_error(File, Line, 'a clause body cannot be a variable')
    ;   Body == true
    ->  Goals = []
    ;   comma_list(Body, Goals)
    ),
    max_nesting(Max),
    (   length(Goals, Len), Len > Max
    ->  model_error(File, Line, 'a clause of ~d conditions: a tree is at most ~d deep', [Len, Max])
    ;   true
    ).

parse_tests([], _, _, _, _, []).
parse_tests([G|Gs], Ctx, Line, P, A, Tests) :-
    Ctx = ctx(File, _, Actions, _, _),
    (   nonvar(G), G = nth1(J, P1, V), P1 == P, atom(V)
    ->  check_cell(Ctx, Line, J),
        check_label(Ctx, Line, V),
        Tests = [eq(cell(J), V)|Tests1],
        Rest = Gs
    ;   nonvar(G), G = nth1(J, P1, V), P1 == P, var(V),
        Gs = [G2|Rest], nonvar(G2), G2 = (\+ memberchk(V2, Vs)), V2 == V,
        is_list(Vs), maplist(atom, Vs)
    ->  check_cell(Ctx, Line, J),
        maplist(check_label(Ctx, Line), Vs),
        sort(Vs, Sorted),
        Tests = [other(cell(J), Sorted)|Tests1]
    ;   nonvar(G), G = (A1 = V), A1 == A, atom(V)
    ->  check_action(Ctx, Line, V),
        Tests = [eq(action, V)|Tests1],
        Rest = Gs
    ;   nonvar(G), G = member(A1, As), A1 == A, is_list(As), maplist(atom, As)
    ->  maplist(check_action(Ctx, Line), As),
        subtract(Actions, As, Excl),
        Tests = [other(action, Excl)|Tests1],
        Rest = Gs
    ;   term_text(G, Text),
        model_error(File, Line, 'cannot read the condition ~w', [Text])
    ),
    parse_tests(Rest, Ctx, Line, P, A, Tests1).

check_cell(ctx(File, N, _, _, _), Line, J) :-
    (   integer(J), between(1, N, J)
    ->  true
    ;   term_text(J, Text),
        model_error(File, Line, '~w is not a cell of the percept (1..~d)', [Text, N])
    ).

check_action(ctx(File, _, Sorted, _, Actions), Line, A) :-
    (   memberchk(A, Sorted)
    ->  true
    ;   term_text(A, Text),
        term_text(Actions, Declared),
        model_error(File, Line, 'unknown action ~w: the file declares actions ~w',
                    [Text, Declared])
    ).

%!  check_label(+Ctx, +Line, +Label) is det.
%
%   Label is one the file declares; else a model-file error naming Line.
check_label(ctx(File, _, _, Labels, _), Line, L) :-
    (   memberchk(L, Labels)
    ->  true
    ;   term_text(L, Text),
        term_text(Labels, Declared),
        model_error(File, Line, 'unknown label ~w: the file declares labels ~w',
                    [Text, Declared])
    ).

%!  paths_tree(+File, +CellPaths, -CellTree) is det.
%
%   `Cell-Paths` (each `Line-path(Tests, Leaf)`) to `Cell-Tree`: the one tree whose
%   root-to-leaf paths are Paths; a model-file error names the line of a path that
%   repeats or contradicts another.
paths_tree(File, Cell-Paths, Cell-Tree) :-
    paths_tree(Paths, File, Cell, Tree).

paths_tree([_-path([], Leaf)], _, _, leaf(Leaf)) :- !.
paths_tree(Paths, File, Cell, _) :-
    select(Line0-path([], _), Paths, Others),
    member(Line-path([], _), Others),
    !,
    model_error(File, Line, 'cell ~d: the same conditions as the clause at line ~d (a clause twice, or a branch lost)', [Cell, Line0]).
paths_tree(Paths, File, Cell, _) :-
    member(Line-path([], _), Paths),
    !,
    model_error(File, Line, 'cell ~d: this clause tests nothing more, but other clauses of the cell test further (inconsistent paths)', [Cell]).
paths_tree(Paths, File, Cell, split(Attr, Branches, Other)) :-
    Paths = [Line0-path([T0|_], _)|_],
    test_attr(T0, Attr),
    (   member(Line-path([T|_], _), Paths),
        \+ test_attr(T, Attr)
    ->  test_attr(T, Attr1),
        attr_text(Attr1, Text1), attr_text(Attr, Text0),
        model_error(File, Line, 'cell ~d: first tests ~w, but the clause at line ~d first tests ~w (inconsistent paths)',
                    [Cell, Text1, Line0, Text0])
    ;   true
    ),
    findall(V-(L-path(Ts, Leaf)), member(L-path([eq(_, V)|Ts], Leaf), Paths), Eq0),
    findall(L-Vs, member(L-path([other(_, Vs)|_], _), Paths), OtherLines),
    findall(L-path(Ts, Leaf), member(L-path([other(_, _)|Ts], Leaf), Paths), OtherPaths),
    keysort(Eq0, Eq),
    group_pairs_by_key(Eq, Groups),
    pairs_keys(Groups, Values),
    forall(member(L-Vs, OtherLines),
           (   Vs == Values
           ->  true
           ;   term_text(Vs, VsText), term_text(Values, ValuesText),
               model_error(File, L, 'cell ~d: the other branch excludes ~w, but the branches are ~w (inconsistent paths)',
                           [Cell, VsText, ValuesText])
           )),
    maplist(branch_tree(File, Cell), Groups, Branches),
    (   OtherPaths == []
    ->  Other = none
    ;   paths_tree(OtherPaths, File, Cell, Other)
    ).

%   branch_tree(+File, +Cell, +Value-Paths, -Value-Tree)
branch_tree(File, Cell, V-Ps, V-Sub) :-
    paths_tree(Ps, File, Cell, Sub).

test_attr(eq(A, _), A).
test_attr(other(A, _), A).

attr_text(action, 'the action').
attr_text(cell(J), Text) :-
    format(atom(Text), 'cell ~d', [J]).
