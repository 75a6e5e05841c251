:- module(rules,
          [ save_model/2,               % +Model, +File
            load_model/2,               % +Model, +File
            set_model_shape/3,          % +Model, +H, +W
            model_shape/3,              % ?Model, ?H, ?W
            model_tree_list/2,          % +Model, -Cells
            put_model_tree_list/2,      % +Model, +Cells
            clear_model_trees/1,        % +Model
            learn_options/2             % +Pairs, -Options
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).

/** <module> Trees <-> clauses: writing and reading world model files

A learned world model is one decision tree per percept cell, stored by the `tree` module
as facts tree:model_tree(Model, Cell, Tree), with

    Tree = leaf(class(Label))            the cell becomes Label
         | leaf(copy(J))                 the cell takes the label of percept cell J (1-based)
         | split(Attr, Branches, Other)  Attr = action | cell(J); Branches a sorted list of
                                         Value-Subtree; Other = none | Subtree, taken by
                                         any value not in Branches

This module writes such a model as a *model file* (SPEC section 8): plain Prolog that
loads in `swipl` with nothing else of the project, defining shape(H, W) and
next(Cell, Action, Percept, Label), one clause per root-to-leaf path, grouped by cell.
A test on the action at a tree's root is the clause head's action argument; every other
test is a body goal, in the path's order:

    nth1(J, P, v)                            percept cell J is v
    nth1(J, P, V1), \+ memberchk(V1, Vs)     percept cell J is none of Vs (the other branch)
    A = a                                    the action is a (tested below the root)
    member(A, As)                            the action is one of As (the other branch)

and a leaf is either the head's Label (a class) or a last goal nth1(K, P, L) (copy cell
K). load_model/2 reads such a file back *as terms* (it is never consulted into the
project), checks it, and rebuilds exactly the trees it was written from.

If the `goal` module has a learned goal test for the model (goal:goal_clauses/2), its
clauses (goal/1 and what goal/1 calls) are written after the transition rules, and handed
back to goal:set_goal_clauses/2 on load.

The view shape must be known to save a model: set_model_shape/3 records it (the Python
side does so when it creates a model); load_model/2 sets it from the file.
*/

:- det(save_model/2).
:- det(load_model/2).
:- det(set_model_shape/3).
:- det(model_tree_list/2).
:- det(put_model_tree_list/2).
:- det(clear_model_trees/1).

:- dynamic model_shape/3.
%   The trees live in the tree module (tree.pl declares the same); declared here too so
%   that this module works, and its tests run, with hand-written trees and no learner.
:- dynamic tree:model_tree/3.

%!  model_shape(?Model, ?H, ?W) is nondet.
%
%   The view shape (rows, columns) recorded for Model.

%!  set_model_shape(+Model, +H:positive_integer, +W:positive_integer) is det.
%
%   Record the view shape of Model, replacing any earlier one.
set_model_shape(Model, H, W) :-
    must_be(atom, Model),
    must_be(positive_integer, H),
    must_be(positive_integer, W),
    retractall(model_shape(Model, _, _)),
    assertz(model_shape(Model, H, W)).

%!  clear_model_trees(+Model) is det.
%
%   Remove every tree of Model, and what the tree module derived from them (options,
%   statistics, memo: tree:clear_model/1 when it is loaded); the experience stays.
clear_model_trees(Model) :-
    (   current_predicate(tree:clear_model/1)
    ->  tree:clear_model(Model)
    ;   retractall(tree:model_tree(Model, _, _))
    ).

%!  learn_options(+Pairs:list, -Options:list) is det.
%
%   Turn `[[Name, Value], ...]` (what Python can send) into `[Name(Value), ...]`, the
%   option list of tree:learn_model/2.
learn_options([], []).
learn_options([[Name, Value]|Pairs], [Opt|Opts]) :-
    Opt =.. [Name, Value],
    learn_options(Pairs, Opts).

actions([down, left, right, up]).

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
%   all its old ones. For tools and tests that build trees by hand.
put_model_tree_list(Model, Cells) :-
    must_be(atom, Model),
    maplist([[C, L], C-T]>>(must_be(positive_integer, C), list_tree(L, T)), Cells, Pairs),
    clear_model_trees(Model),
    forall(member(C-T, Pairs), assertz(tree:model_tree(Model, C, T))).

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

                 /*******************************
                 *            SAVING            *
                 *******************************/

%!  save_model(+Model, +File) is det.
%
%   Write Model's trees (and its goal test, if the goal module has one) to File as a
%   model file. The file is written whole or not at all: to a temporary file in the same
%   directory, renamed over File at the end. Raises an error if Model has no shape.
save_model(Model, File) :-
    must_be(atom, Model),
    (   model_shape(Model, H, W)
    ->  true
    ;   throw(error(existence_error(model_shape, Model),
                    context(save_model/2, 'the view shape of the model is not known')))
    ),
    findall(Cell-Tree, tree:model_tree(Model, Cell, Tree), Pairs0),
    keysort(Pairs0, Pairs),
    goal_clauses(Model, GoalClauses),
    absolute_file_name(File, Abs),
    file_directory_name(Abs, Dir),
    file_base_name(Abs, Base),
    R is random(1000000000),
    format(atom(Tmp), '~w/.~w.~d.tmp', [Dir, Base, R]),
    setup_call_cleanup(
        open(Tmp, write, Out, [encoding(utf8)]),
        catch(write_model(Out, Model, H, W, Pairs, GoalClauses), E,
              ( close(Out), delete_file(Tmp), throw(E) )),
        close(Out)),
    rename_file(Tmp, Abs).

goal_clauses(Model, Clauses) :-
    (   current_predicate(goal:goal_clauses/2)
    ->  goal:goal_clauses(Model, Rule)
    ;   Rule = []
    ),
    (   current_predicate(goal:goal_example_clauses/2)
    ->  goal:goal_example_clauses(Model, Examples)
    ;   Examples = []
    ),
    Clauses = Rule-Examples.

write_model(Out, Model, H, W, Pairs, GoalClauses) :-
    N is H*W,
    Agent is (H // 2)*W + W // 2 + 1,
    pairs_keys(Pairs, Cells),
    length(Cells, NTrees),
    format(Out, '%  LEAD1 world model ~q: learned action definitions, as plain Prolog.~n', [Model]),
    format(Out, '%~n', []),
    format(Out, '%  View: ~d rows x ~d columns; cells 1..~d row by row (cell 1 top left);~n',
           [H, W, N]),
    format(Out, '%  the agent\'s cell is ~d.~n', [Agent]),
    format(Out, '%  next(Cell, Action, Percept, Label): after Action in Percept (a list of ~d~n', [N]),
    format(Out, '%  labels), Cell shows Label; it fails where the model has no prediction.~n', []),
    format(Out, '%  Each clause is one root-to-leaf path of the cell\'s decision tree;~n', []),
    format(Out, '%  ~d of ~d cells have a tree.~n', [NTrees, N]),
    format(Out, '%~n', []),
    format(Out, '%  Plain SWI-Prolog, nothing else needed:~n', []),
    format(Out, '%      ?- consult(\'this-file.pl\').~n', []),
    format(Out, '%      ?- next(~d, right, Percept, Label).          % one cell~n', [Agent]),
    format(Out, '%      ?- findall(C-L, next(C, right, Percept, L), Next).   % the whole percept~n', []),
    format(Out, '%      ?- listing(next/4).~n', []),
    format(Out, '%  Written by lead1 (lead1 rules show/diff read it); lead1 checks it on load.~n~n', []),
    format(Out, 'shape(~d, ~d).~n', [H, W]),
    forall(member(Cell-Tree, Pairs), write_cell(Out, W, Cell, Tree)),
    GoalClauses = Rule-Examples,
    (   Rule == []
    ->  true
    ;   format(Out, '~n%  Goal test: goal(Percept) holds in the goal percepts.~n~n', []),
        forall(member(C, Rule), portray_clause(Out, C))
    ),
    (   Examples == []
    ->  true
    ;   format(Out, '~n%  The <percept, reward> pairs the goal test was induced from.~n~n', []),
        forall(member(C, Examples), portray_clause(Out, C))
    ).

write_cell(Out, W, Cell, Tree) :-
    Row is (Cell - 1) // W + 1,
    Col is (Cell - 1) mod W + 1,
    format(Out, '~n% cell ~d (row ~d, column ~d)~n', [Cell, Row, Col]),
    forall(tree_path(Tree, Tests, Leaf), write_path(Out, Cell, Tests, Leaf)).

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

write_path(Out, Cell, Tests0, Leaf) :-
    (   Tests0 = [eq(action, A0)|Tests]
    ->  format(atom(ActArg), '~q', [A0])
    ;   Tests = Tests0,
        (   member(T, Tests), test_attr(T, action)
        ->  ActArg = 'A'
        ;   ActArg = '_'
        )
    ),
    foldl(test_goals, Tests, GoalLists, 1, _),
    append(GoalLists, Goals0),
    leaf_goals(Leaf, LabelArg, LeafGoals),
    append(Goals0, LeafGoals, Goals),
    (   Goals == []
    ->  format(Out, 'next(~d, ~w, _, ~w).~n', [Cell, ActArg, LabelArg])
    ;   (   ( Leaf = copy(_) ; member(CT, Tests), test_attr(CT, cell(_)) )
        ->  PArg = 'P'
        ;   PArg = '_'
        ),
        format(Out, 'next(~d, ~w, ~w, ~w) :-~n', [Cell, ActArg, PArg, LabelArg]),
        atomic_list_concat(Goals, ',\n    ', Body),
        format(Out, '    ~w.~n', [Body])
    ).

test_attr(eq(A, _), A).
test_attr(other(A, _), A).

test_goals(eq(action, V), [G], N, N) :-
    format(atom(G), 'A = ~q', [V]).
test_goals(other(action, Vs), [G], N, N) :-
    actions(All),
    subtract(All, Vs, Rest),
    atom_list_text(Rest, Text),
    format(atom(G), 'member(A, ~w)', [Text]).
test_goals(eq(cell(J), V), [G], N, N) :-
    format(atom(G), 'nth1(~d, P, ~q)', [J, V]).
test_goals(other(cell(J), Vs), [G1, G2], N, N1) :-
    N1 is N + 1,
    format(atom(G1), 'nth1(~d, P, V~d)', [J, N]),
    atom_list_text(Vs, Text),
    format(atom(G2), '\\+ memberchk(V~d, ~w)', [N, Text]).

atom_list_text(Atoms, Text) :-
    maplist([A, Q]>>format(atom(Q), '~q', [A]), Atoms, Qs),
    atomic_list_concat(Qs, ', ', Inner),
    format(atom(Text), '[~w]', [Inner]).

leaf_goals(class(Label), LabelArg, []) :-
    format(atom(LabelArg), '~q', [Label]).
leaf_goals(copy(J), 'L', [G]) :-
    format(atom(G), 'nth1(~d, P, L)', [J]).

                 /*******************************
                 *            LOADING           *
                 *******************************/

%!  load_model(+Model, +File) is det.
%
%   Read the model file File as terms (never consulting it), check it and make its trees
%   Model's trees, replacing all of Model's old trees; set Model's shape from it. Goal
%   clauses (goal/1 and the predicates it calls) go to goal:set_goal_clauses/2 when the
%   goal module is loaded. A damaged file raises
%   `error(lead1_model_file(File, Line, Message), _)` and changes nothing.
load_model(Model, File) :-
    must_be(atom, Model),
    absolute_file_name(File, Abs),
    (   exists_file(Abs)
    ->  true
    ;   model_error(File, 0, 'no such file')
    ),
    setup_call_cleanup(
        open(Abs, read, In, [encoding(utf8)]),
        read_clauses(In, File, Clauses),
        close(In)),
    classify(Clauses, File, Shapes, Nexts, Others),
    file_shape(Shapes, File, H, W),
    N is H*W,
    goal_part(Others, File, GoalClauses),
    maplist(parse_next(File, N), Nexts, Paths0),
    keysort(Paths0, Paths),
    group_pairs_by_key(Paths, ByCell),
    maplist(cell_tree(File), ByCell, Trees),
    (   current_predicate(goal:set_goal_clauses/2)
    ->  pairs_values(GoalClauses, GoalTerms),
        catch(goal:set_goal_clauses(Model, [shape(H, W)|GoalTerms]), E,
              goal_error(E, File, GoalClauses))
    ;   true
    ),
    % everything checked: replace
    clear_model_trees(Model),
    forall(member(Cell-Tree, Trees), assertz(tree:model_tree(Model, Cell, Tree))),
    set_model_shape(Model, H, W).

goal_error(error(domain_error(goal_clause, C), context(_, Message)), File, Clauses) :-
    !,
    (   member(Line-C1, Clauses), C1 =@= C
    ->  true
    ;   Line = 0
    ),
    model_error(File, Line, Message).
goal_error(E, _, _) :-
    throw(E).

model_error(File, Line, Message) :-
    throw(error(lead1_model_file(File, Line, Message), _)).

model_error(File, Line, Format, Args) :-
    format(atom(Message), Format, Args),
    model_error(File, Line, Message).

:- multifile prolog:message//1.
prolog:message(error(lead1_model_file(File, Line, Message), _)) -->
    (   { Line > 0 }
    ->  [ '~w:~d: ~w'-[File, Line, Message] ]
    ;   [ '~w: ~w'-[File, Message] ]
    ).

%   read_clauses(+In, +File, -Clauses): Line-Term pairs, in file order.
read_clauses(In, File, Clauses) :-
    catch(read_term(In, T, [term_position(Pos), syntax_errors(error)]), E,
          read_error(E, File)),
    (   T == end_of_file
    ->  Clauses = []
    ;   stream_position_data(line_count, Pos, Line),
        Clauses = [Line-T|Rest],
        read_clauses(In, File, Rest)
    ).

read_error(error(syntax_error(What), Context), File) :-
    !,
    (   Context = stream(_, Line, _, _)
    ->  true
    ;   Context = file(_, Line, _, _)
    ->  true
    ;   Line = 0
    ),
    model_error(File, Line, 'syntax error: ~w', [What]).
read_error(E, _) :-
    throw(E).

classify([], _, [], [], []).
classify([Line-T|Ts], File, Shapes, Nexts, Others) :-
    (   var(T)
    ->  model_error(File, Line, 'a variable is not a clause')
    ;   T = (:- _)
    ->  model_error(File, Line, 'unexpected directive ~q', [T])
    ;   clause_head(T, Head),
        (   var(Head) ; \+ callable(Head) )
    ->  model_error(File, Line, 'not a clause: ~q', [T])
    ;   clause_head(T, shape(_, _))
    ->  Shapes = [Line-T|Shapes1],
        classify(Ts, File, Shapes1, Nexts, Others)
    ;   clause_head(T, next(_, _, _, _))
    ->  Nexts = [Line-T|Nexts1],
        classify(Ts, File, Shapes, Nexts1, Others)
    ;   Others = [Line-T|Others1],
        classify(Ts, File, Shapes, Nexts, Others1)
    ).

clause_head((H :- _), H) :- !.
clause_head(H, H).

file_shape([], File, _, _) :-
    model_error(File, 0, 'no shape(H, W) fact').
file_shape([Line-T], File, H, W) :-
    !,
    (   T = shape(H, W), integer(H), integer(W), H > 0, W > 0
    ->  true
    ;   model_error(File, Line, 'shape must be a fact shape(H, W) of positive integers, not ~q', [T])
    ).
file_shape([_, Line-_|_], File, _, _) :-
    model_error(File, Line, 'a second shape/2 clause').

%   goal_part(+Others, +File, -GoalClauses): the goal test's clauses: those of the
%   predicates goal:goal_support_predicate/1 names when the goal module is loaded, else
%   those of goal/1, goal_example/4 and every predicate goal/1 calls (transitively). Any
%   other clause is an error.
goal_part(Others, File, GoalClauses) :-
    (   current_predicate(goal:goal_support_predicate/1)
    ->  findall(PI, goal:goal_support_predicate(PI), Reach)
    ;   reachable([goal/1], Others, [goal_example/4], Reach)
    ),
    partition(defines_one_of(Reach), Others, Goal, Unknown),
    (   Unknown = [Line-C|_]
    ->  clause_head(C, H), functor(H, F, A),
        model_error(File, Line, 'unknown clause for ~q (a model file defines shape/2, next/4 and goal/1)', [F/A])
    ;   GoalClauses = Goal
    ).

defines_one_of(PIs, _-Clause) :-
    clause_head(Clause, Head),
    functor(Head, F, A),
    memberchk(F/A, PIs).

reachable([], _, Seen, Seen).
reachable([PI|PIs], Clauses, Seen, Reach) :-
    (   memberchk(PI, Seen)
    ->  reachable(PIs, Clauses, Seen, Reach)
    ;   PI = F/A,
        findall(Called,
                ( member(_-C, Clauses), C = (H :- B), functor(H, F, A),
                  body_called(B, Called) ),
                New),
        append(PIs, New, Todo),
        reachable(Todo, Clauses, [PI|Seen], Reach)
    ).

body_called(B, _) :- var(B), !, fail.
body_called((A, B), PI) :- !, ( body_called(A, PI) ; body_called(B, PI) ).
body_called((A ; B), PI) :- !, ( body_called(A, PI) ; body_called(B, PI) ).
body_called((A -> B), PI) :- !, ( body_called(A, PI) ; body_called(B, PI) ).
body_called((A *-> B), PI) :- !, ( body_called(A, PI) ; body_called(B, PI) ).
body_called(\+ A, PI) :- !, body_called(A, PI).
body_called(findall(_, G, _), PI) :- !, body_called(G, PI).
body_called(forall(A, B), PI) :- !, ( body_called(A, PI) ; body_called(B, PI) ).
body_called(aggregate_all(_, G, _), PI) :- !, body_called(G, PI).
body_called(G, F/A) :- callable(G), functor(G, F, A).

%   parse_next(+File, +N, +Line-Clause, -Cell-(Line-path(Tests, Leaf)))
parse_next(File, N, Line-Clause, Cell-(Line-path(Tests, Leaf))) :-
    clause_head(Clause, next(Cell, ActArg, P, LabelArg)),
    (   Clause = (_ :- Body) -> body_list(Body, Goals) ; Goals = [] ),
    (   integer(Cell), between(1, N, Cell)
    ->  true
    ;   model_error(File, Line, 'cell ~q is not a cell of the view (1..~d)', [Cell, N])
    ),
    (   var(P)
    ->  true
    ;   model_error(File, Line, 'the percept argument of next/4 must be a variable')
    ),
    (   atom(ActArg)
    ->  check_action(File, Line, ActArg),
        Tests = [eq(action, ActArg)|Tests1],
        A = none
    ;   var(ActArg)
    ->  Tests = Tests1,
        A = ActArg
    ;   model_error(File, Line, 'the action argument must be an action or a variable')
    ),
    (   atom(LabelArg)
    ->  Leaf = class(LabelArg),
        CondGoals = Goals
    ;   var(LabelArg),
        append(CondGoals, [Last], Goals),
        nonvar(Last), Last = nth1(K, P1, L1), P1 == P, L1 == LabelArg
    ->  check_cell(File, Line, N, K),
        Leaf = copy(K)
    ;   model_error(File, Line, 'the clause must end in a label or in nth1(K, P, Label) copying a cell')
    ),
    parse_tests(CondGoals, File, Line, N, P, A, Tests1).

body_list(B, _) :- var(B), !, fail.
body_list((A, B), Gs) :- !, body_list(A, G1), body_list(B, G2), append(G1, G2, Gs).
body_list(G, [G]).

parse_tests([], _, _, _, _, _, []).
parse_tests([G|Gs], File, Line, N, P, A, Tests) :-
    (   nonvar(G), G = nth1(J, P1, V), P1 == P, atom(V)
    ->  check_cell(File, Line, N, J),
        Tests = [eq(cell(J), V)|Tests1],
        Rest = Gs
    ;   nonvar(G), G = nth1(J, P1, V), P1 == P, var(V),
        Gs = [G2|Rest], nonvar(G2), G2 = (\+ memberchk(V2, Vs)), V2 == V,
        is_list(Vs), maplist(atom, Vs)
    ->  check_cell(File, Line, N, J),
        sort(Vs, Sorted),
        Tests = [other(cell(J), Sorted)|Tests1]
    ;   nonvar(G), G = (A1 = V), A1 == A, atom(V)
    ->  check_action(File, Line, V),
        Tests = [eq(action, V)|Tests1],
        Rest = Gs
    ;   nonvar(G), G = member(A1, As), A1 == A, is_list(As), maplist(atom, As)
    ->  maplist(check_action(File, Line), As),
        actions(All),
        subtract(All, As, Excl),
        Tests = [other(action, Excl)|Tests1],
        Rest = Gs
    ;   model_error(File, Line, 'cannot read the condition ~q', [G])
    ),
    parse_tests(Rest, File, Line, N, P, A, Tests1).

check_cell(File, Line, N, J) :-
    (   integer(J), between(1, N, J)
    ->  true
    ;   model_error(File, Line, '~q is not a cell of the view (1..~d)', [J, N])
    ).

check_action(File, Line, A) :-
    actions(All),
    (   memberchk(A, All)
    ->  true
    ;   model_error(File, Line, 'unknown action ~q', [A])
    ).

%   cell_tree(+File, +Cell-Paths, -Cell-Tree): the one tree whose paths are Paths.
cell_tree(File, Cell-Paths, Cell-Tree) :-
    paths_tree(Paths, File, Cell, Tree).

paths_tree([_-path([], Leaf)], _, _, leaf(Leaf)) :- !.
paths_tree(Paths, File, Cell, _) :-
    member(Line-path([], _), Paths),
    !,
    model_error(File, Line, 'cell ~d: this clause tests nothing more, but other clauses of the cell test further (inconsistent paths)', [Cell]).
paths_tree(Paths, File, Cell, split(Attr, Branches, Other)) :-
    Paths = [Line0-path([T0|_], _)|_],
    test_attr(T0, Attr),
    (   member(Line-path([T|_], _), Paths),
        \+ test_attr(T, Attr)
    ->  model_error(File, Line, 'cell ~d: first tests ~w, but the clause at line ~d first tests ~w (inconsistent paths)',
                    [Cell, T, Line0, T0])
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
           ;   model_error(File, L, 'cell ~d: the other branch excludes ~q, but the branches are ~q (inconsistent paths)',
                           [Cell, Vs, Values])
           )),
    maplist([V-Ps, V-Sub]>>paths_tree(Ps, File, Cell, Sub), Groups, Branches),
    (   OtherPaths == []
    ->  Other = none
    ;   paths_tree(OtherPaths, File, Cell, Other)
    ).
