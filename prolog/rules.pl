:- module(rules,
          [ save_model/2,               % +Model, +File
            load_model/2,               % +Model, +File
            model_tree_list/2,          % +Model, -Cells
            put_model_tree_list/2,      % +Model, +Cells
            clear_model_trees/1,        % +Model
            goal_clauses/2,             % +Model, -Clauses
            goal_example_clauses/2,     % +Model, -Clauses
            set_goal_clauses/2,         % +Model, +Clauses
            goal_support_predicate/1    % ?Name/Arity
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(error)).
:- use_module(library(yall)).
:- use_module(library(pure_input), [stream_to_lazy_list/2]).
:- use_module(vocabulary).
:- use_module(learner/tree).
:- use_module(goal).
:- reexport(vocabulary, [set_model_shape/3, model_shape/3]).

/** <module> Model files: a world model (trees, vocabulary, goal test) as plain Prolog

A learned world model is one decision tree per percept cell, stored by the `tree` module
as facts tree:model_tree(Model, Cell, Tree), with

    Tree = leaf(class(Label))            the cell becomes Label
         | leaf(copy(J))                 the cell takes the label of percept cell J (1-based)
         | split(Attr, Branches, Other)  Attr = action | cell(J); Branches a sorted list of
                                         Value-Subtree; Other = none | Subtree, taken by
                                         any value not in Branches

This module writes such a model as a *model file* (docs/formats.md): plain Prolog that
loads in `swipl` with nothing else of the project. It holds the model's vocabulary
(vocabulary.pl) as facts

    shape(H, W).                         the view: H rows, W columns, cells 1..H*W
    actions([A1, ...]).                  the actions, in the environment's order
    labels([L1, ...]).                   the labels the model knows
    attributes([Name, ...]).             values after the grid: cells H*W+1, ...
    wraps(Bool).                         whether the view wraps around its edges

and next(Cell, Action, Percept, Label), one clause per root-to-leaf path, grouped by
cell. A test on the action at a tree's root is the clause head's action argument; every
other test is a body goal, in the path's order:

    nth1(J, P, v)                            percept cell J is v
    nth1(J, P, V1), \+ memberchk(V1, Vs)     percept cell J is none of Vs (the other branch)
    A = a                                    the action is a (tested below the root)
    member(A, As)                            the action is one of As (the other branch: the
                                             model's actions not tested, in standard order)

and a leaf is either the head's Label (a class) or a last goal nth1(K, P, L) (copy cell
K). load_model/2 reads such a file back *as terms* (it is never consulted into the
project), checks it (every cell, action and label against the file's vocabulary) and
rebuilds exactly the trees it was written from. A file without the vocabulary facts
after shape/2 (written before they existed) is read with the paper's vocabulary.

The goal test (goal.pl) is written after the transition rules: goal/1, one clause per
disjunct, the support predicates it calls (goal_support_predicate/1, they need only
shape/2), and the stored <percept, reward> pairs as goal_example(H, W, Reward, Percept).
*/

:- det(save_model/2).
:- det(load_model/2).
:- det(model_tree_list/2).
:- det(put_model_tree_list/2).
:- det(clear_model_trees/1).
:- det(goal_clauses/2).
:- det(goal_example_clauses/2).
:- det(set_goal_clauses/2).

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

                 /*******************************
                 *            SAVING            *
                 *******************************/

%!  save_model(+Model, +File) is det.
%
%   Write Model's vocabulary, trees and goal test to File as a model file. A regular file
%   is written whole or not at all: to a temporary file in the same directory, renamed
%   over File at the end. A special file (a device such as /dev/null, a FIFO) is written
%   in place: a rename would replace it by a regular file. Raises an error if Model has
%   no vocabulary, and `error(lead1_output(File, Reason), _)` if File cannot be written
%   (Reason the system's, e.g. 'No space left on device'). An action or label that the
%   trees or the goal test use but the vocabulary lacks (the model met it after its
%   vocabulary was set) is declared after the others, so that the file reads back.
save_model(Model, File) :-
    must_be(atom, Model),
    (   vocabulary:model_shape(Model, _, _)
    ->  model_vocabulary(Model, V0)
    ;   throw(error(existence_error(model_shape, Model),
                    context(save_model/2, 'the view shape of the model is not known')))
    ),
    findall(Cell-Tree, tree:model_tree(Model, Cell, Tree), Pairs0),
    keysort(Pairs0, Pairs),
    goal_clauses(Model, Rule),
    goal_example_clauses(Model, Examples),
    declare_used(V0, Pairs, Rule, Examples, V),
    absolute_file_name(File, Abs),
    catch(write_file(Abs, model_text(Model, V, Pairs, Rule-Examples)), E,
          output_error(E, File)).

model_text(Model, V, Pairs, Rule-Examples, Out) :-
    write_model(Out, Model, V, Pairs, Rule-Examples),
    write_fail(Out, Model, Rule).

%   write_file(+Abs, :Write): call(Write, Stream) on Abs, whole (temporary file and a
%   rename) or, for a special file, in place
write_file(Abs, Write) :-
    (   \+ exists_file(Abs), \+ exists_directory(Abs), access_file(Abs, exist)
    ->  setup_call_cleanup(open(Abs, write, Out, [encoding(utf8)]),
                           call(Write, Out),
                           close(Out))
    ;   file_directory_name(Abs, Dir),
        file_base_name(Abs, Base),
        R is random(1000000000),
        format(atom(Tmp), '~w/.~w.~d.tmp', [Dir, Base, R]),
        catch(( setup_call_cleanup(open(Tmp, write, Out, [encoding(utf8)]),
                                   call(Write, Out),
                                   close(Out)),
                rename_file(Tmp, Abs)
              ), E,
              ( catch(delete_file(Tmp), _, true), throw(E) ))
    ).

%   output_error(+Error, +File): a system error while writing File as
%   lead1_output(File, Reason); other errors unchanged
output_error(error(_, context(_, Reason)), File) :-
    atomic(Reason), Reason \== '',
    !,
    throw(error(lead1_output(File, Reason), _)).
output_error(E, _) :-
    throw(E).

%   declare_used(+Vocab0, +Pairs, +GoalRule, +Examples, -Vocab): Vocab0 with every action
%   and label the trees, the goal rule and the goal examples use (in order of first use,
%   after the declared ones)
declare_used(V0, Pairs, Rule, Examples, V) :-
    vocab_actions(V0, As0),
    vocab_labels(V0, Ls0),
    findall(A, ( member(_-T, Pairs), tree_uses(T, action, A) ), UsedAs),
    findall(L, ( member(_-T, Pairs), tree_uses(T, label, L)
               ; member(C, Rule), goal_clause_label(C, L)
               ; member(goal_example(_, _, _, P), Examples), member(L, P)
               ), UsedLs),
    add_new(UsedAs, As0, As),
    add_new(UsedLs, Ls0, Ls),
    set_actions_of_vocab(As, V0, V1),
    set_labels_of_vocab(Ls, V1, V).

add_new(Used, Known, All) :-
    foldl([X, K0, K]>>( memberchk(X, K0) -> K = K0 ; append(K0, [X], K) ), Used, Known, All).

%   tree_uses(+Tree, ?Kind, -Value): an action or label that Tree tests or predicts
tree_uses(leaf(class(L)), label, L).
tree_uses(split(Attr, Branches, Other), Kind, V) :-
    (   member(V0-_, Branches),
        ( Attr == action -> Kind = action ; Kind = label ),
        V = V0
    ;   member(_-Sub, Branches), tree_uses(Sub, Kind, V)
    ;   Other \== none, tree_uses(Other, Kind, V)
    ).

goal_clause_label((goal(_) :- Body), L) :-
    conj_member(G, Body),
    G =.. [F, _|Args],
    literal_label(F, Args, L).

literal_label(at, [_, _, L], L).
literal_label(F, [L, _], L) :- memberchk(F, [near, within, none_within]).

conj_member(G, (A, B)) :- !, ( conj_member(G, A) ; conj_member(G, B) ).
conj_member(G, G).

write_model(Out, Model, V, Pairs, GoalClauses) :-
    vocab_height(V, H), vocab_width(V, W),
    vocab_actions(V, Actions), vocab_labels(V, Labels),
    vocab_attributes(V, Attributes), vocab_wraps(V, Wraps),
    N is H*W,
    length(Attributes, K),
    Size is N + K,
    Agent is (H // 2)*W + W // 2 + 1,
    (   memberchk(right, Actions) -> Example = right ; Actions = [Example|_] ),
    pairs_keys(Pairs, Cells),
    length(Cells, NTrees),
    format(Out, '%  LEAD1 world model ~q: learned action definitions, as plain Prolog.~n', [Model]),
    format(Out, '%~n', []),
    format(Out, '%  View: ~d rows x ~d columns; cells 1..~d row by row (cell 1 top left);~n',
           [H, W, N]),
    format(Out, '%  the agent\'s cell is ~d.~n', [Agent]),
    forall(nth1(I, Attributes, Name),
           ( C is N + I,
             format(Out, '%  Cell ~d is the attribute ~q.~n', [C, Name]) )),
    format(Out, '%  next(Cell, Action, Percept, Label): after Action in Percept (a list of ~d~n', [Size]),
    format(Out, '%  labels), Cell shows Label; it fails where the model has no prediction.~n', []),
    format(Out, '%  Each clause is one root-to-leaf path of the cell\'s decision tree;~n', []),
    format(Out, '%  ~d of ~d cells have a tree.~n', [NTrees, Size]),
    format(Out, '%~n', []),
    format(Out, '%  Plain SWI-Prolog, nothing else needed:~n', []),
    format(Out, '%      ?- consult(\'this-file.pl\').~n', []),
    format(Out, '%      ?- next(~d, ~q, Percept, Label).          % one cell~n', [Agent, Example]),
    format(Out, '%      ?- findall(C-L, next(C, ~q, Percept, L), Next).   % the whole percept~n', [Example]),
    format(Out, '%      ?- listing(next/4).~n', []),
    format(Out, '%  Written by lead1 (lead1 rules show/diff read it); lead1 checks it on load.~n~n', []),
    format(Out, 'shape(~d, ~d).~n', [H, W]),
    portray_clause(Out, actions(Actions)),
    portray_clause(Out, labels(Labels)),
    portray_clause(Out, attributes(Attributes)),
    portray_clause(Out, wraps(Wraps)),
    msort(Actions, Sorted),
    forall(member(Cell-Tree, Pairs), write_cell(Out, W, N, Attributes, Sorted, Cell, Tree)),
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

write_cell(Out, W, N, Attributes, Actions, Cell, Tree) :-
    (   Cell > N
    ->  I is Cell - N,
        nth1(I, Attributes, Name),
        format(Out, '~n% cell ~d (attribute ~q)~n', [Cell, Name])
    ;   Row is (Cell - 1) // W + 1,
        Col is (Cell - 1) mod W + 1,
        format(Out, '~n% cell ~d (row ~d, column ~d)~n', [Cell, Row, Col])
    ),
    forall(tree_path(Tree, Tests, Leaf), write_path(Out, Actions, Cell, Tests, Leaf)).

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

write_path(Out, Actions, Cell, Tests0, Leaf) :-
    (   Tests0 = [eq(action, A0)|Tests]
    ->  format(atom(ActArg), '~q', [A0])
    ;   Tests = Tests0,
        (   member(T, Tests), test_attr(T, action)
        ->  ActArg = 'A'
        ;   ActArg = '_'
        )
    ),
    foldl(test_goals(Actions), Tests, GoalLists, 1, _),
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

%   test_goals(+Actions, +Test, -Goals, +N0, -N): the body goals of one test; Actions are
%   the model's actions in standard order (the other branch of an action test names the
%   rest of them)
test_goals(_, eq(action, V), [G], N, N) :-
    format(atom(G), 'A = ~q', [V]).
test_goals(Actions, other(action, Vs), [G], N, N) :-
    subtract(Actions, Vs, Rest),
    atom_list_text(Rest, Text),
    format(atom(G), 'member(A, ~w)', [Text]).
test_goals(_, eq(cell(J), V), [G], N, N) :-
    format(atom(G), 'nth1(~d, P, ~q)', [J, V]).
test_goals(_, other(cell(J), Vs), [G1, G2], N, N1) :-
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
                 *        THE GOAL TEST         *
                 *******************************/

%!  goal_support_predicate(?PI) is nondet.
%
%   The predicates (Name/Arity) that goal_clauses/2 and goal_example_clauses/2 define:
%   goal/1, the literals near/3, within/3, none_within/3, at/4, their helpers
%   goal_cell/5 and goal_agent_cell/5, and goal_example/4.
goal_support_predicate(goal/1).
goal_support_predicate(near/3).
goal_support_predicate(within/3).
goal_support_predicate(none_within/3).
goal_support_predicate(at/4).
goal_support_predicate(goal_cell/5).
goal_support_predicate(goal_agent_cell/5).
goal_support_predicate(goal_example/4).

% The support clauses: what goal/1 calls. They need shape(H, W) from the model file, and
% compute the offsets and distances of goal.pl (its module header) over the grid cells
% only (a percept's attribute values after them are no cells of the view).
support_clause((near(P, L, D) :- goal_cell(P, _, _, D1, L), D1 =:= D, !)).
support_clause((within(P, L, D) :- goal_cell(P, _, _, D1, L), D1 =< D, !)).
support_clause((none_within(P, L, D) :- \+ within(P, L, D))).
support_clause((at(P, DR, DC, L) :- goal_cell(P, DR1, DC1, _, L), DR1 =:= DR, DC1 =:= DC, !)).
support_clause((goal_cell(P, DR, DC, D, L) :-
                    shape(H, W),
                    goal_agent_cell(P, H, W, AR, AC),
                    nth0(I, P, L),
                    I < H * W,
                    R is I // W,
                    C is I mod W,
                    DR is (R - AR + H // 2) mod H - H // 2,
                    DC is (C - AC + W // 2) mod W - W // 2,
                    D is abs(DR) + abs(DC))).
support_clause((goal_agent_cell(P, H, W, AR, AC) :-
                    (   nth0(I, P, agent),
                        I < H * W
                    ->  true
                    ;   I is (H // 2) * W + W // 2
                    ),
                    AR is I // W,
                    AC is I mod W)).

% The same two helpers as model files wrote them before percepts had attributes: still
% read (they agree on percepts without attributes, the only ones such files knew).
legacy_support_clause((goal_cell(P, DR, DC, D, L) :-
                           shape(H, W),
                           goal_agent_cell(P, H, W, AR, AC),
                           nth0(I, P, L),
                           R is I // W,
                           C is I mod W,
                           DR is (R - AR + H // 2) mod H - H // 2,
                           DC is (C - AC + W // 2) mod W - W // 2,
                           D is abs(DR) + abs(DC))).
legacy_support_clause((goal_agent_cell(P, H, W, AR, AC) :-
                           (   nth0(I, P, agent)
                           ->  true
                           ;   I is (H // 2) * W + W // 2
                           ),
                           AR is I // W,
                           AC is I mod W)).

%!  goal_clauses(+Model, -Clauses:list) is det.
%
%   Model's goal test as clause terms for a model file: one `goal(P) :- Literals` clause
%   per disjunct (`goal(_)` for the empty conjunction), then the support clauses (they
%   use the file's shape(H, W)). [] when Model has no goal test. The stored pairs are not
%   included: goal_example_clauses/2 gives them.
goal_clauses(Model, Clauses) :-
    goal:goal_rule_terms(Model, Terms),
    (   Terms == none
    ->  Clauses = []
    ;   maplist(goal_clause, Terms, GoalClauses),
        findall(C, support_clause(C), Support),
        append(GoalClauses, Support, Clauses)
    ).

goal_clause([], goal(_)) :- !.
goal_clause(Term, (goal(P) :- Body)) :-
    maplist(lit_goal(P), Term, Goals),
    list_conj(Goals, Body).

lit_goal(P, T, G) :-
    T =.. [F|Args],
    G =.. [F, P|Args].

list_conj([G], G) :- !.
list_conj([G|Gs], (G, C)) :- list_conj(Gs, C).

conj_list(C, _) :- var(C), !, fail.
conj_list((A, B), Gs) :- !, conj_list(A, G1), conj_list(B, G2), append(G1, G2, Gs).
conj_list(G, [G]).

%!  goal_example_clauses(+Model, -Clauses:list) is det.
%
%   Model's stored pairs as facts goal_example(H, W, Reward, Percept), in the order they
%   were stored.
goal_example_clauses(Model, Clauses) :-
    goal:goal_pairs(Model, Pairs),
    maplist([pair(H, W, R, P), goal_example(H, W, R, P)]>>true, Pairs, Clauses).

%!  set_goal_clauses(+Model, +Clauses:list) is det.
%
%   Restore Model's goal test from clauses in the form goal_clauses/2 and
%   goal_example_clauses/2 write: its goal/1 clauses become the rule (none: no rule);
%   support clauses must be those goal_clauses/2 writes; goal_example/4 facts replace the
%   stored pairs (without them the stored pairs are kept). Anything else raises
%   `domain_error(goal_clause, Clause)` naming the clause, and changes nothing.
set_goal_clauses(Model, Clauses) :-
    must_be(atom, Model),
    must_be(list, Clauses),
    foldl(classify_goal_clause, Clauses, parts([], []), parts(Terms0, Examples0)),
    reverse(Terms0, Terms),
    reverse(Examples0, Examples),
    install_goal(Model, Terms, Examples).

install_goal(Model, Terms, Examples) :-
    (   Examples == []
    ->  true
    ;   maplist([goal_example(H, W, R, P), pair(H, W, R, P)]>>true, Examples, Pairs),
        goal:set_goal_pairs(Model, Pairs)
    ),
    (   Terms == []
    ->  goal:set_goal_rule_terms(Model, none)
    ;   goal:set_goal_rule_terms(Model, Terms)
    ).

classify_goal_clause(C, parts(Ts, Es), Parts) :-
    (   var(C)
    ->  bad_goal_clause(C, 'a variable is not a clause')
    ;   C = goal(P)
    ->  (   var(P)
        ->  Parts = parts([[]|Ts], Es)
        ;   bad_goal_clause(C, 'the argument of a goal/1 fact must be a variable')
        )
    ;   C = (goal(P) :- Body)
    ->  parse_goal_body(C, P, Body, Term),
        Parts = parts([Term|Ts], Es)
    ;   C = goal_example(H, W, R, P)
    ->  (   integer(H), integer(W), H > 0, W > 0, ( R == 0 ; R == 1 ), is_list(P)
        ->  Parts = parts(Ts, [C|Es])
        ;   bad_goal_clause(C, 'expected goal_example(H, W, Reward, Percept)')
        )
    ;   ( support_clause(S) ; legacy_support_clause(S) ), C =@= S
    ->  Parts = parts(Ts, Es)
    ;   bad_goal_clause(C, 'not a goal test clause in the form goal_clauses/2 writes')
    ).

parse_goal_body(C, P, Body, Term) :-
    (   var(P)
    ->  true
    ;   bad_goal_clause(C, 'the argument of goal/1 must be a variable')
    ),
    (   conj_list(Body, Goals)
    ->  true
    ;   bad_goal_clause(C, 'the body must be a conjunction of literals')
    ),
    maplist(parse_literal(C, P), Goals, Term).

parse_literal(C, P, G, T) :-
    (   nonvar(G),
        G =.. [F, P1|Args], P1 == P,
        T =.. [F|Args],
        goal:goal_literal(T)
    ->  true
    ;   format(string(Msg),
               "literal ~q is not near(P, L, D), within(P, L, D), none_within(P, L, D) or at(P, DR, DC, L)",
               [G]),
        bad_goal_clause(C, Msg)
    ).

bad_goal_clause(C, Why) :-
    format(string(Msg), "goal test clause ~q: ~w", [C, Why]),
    throw(error(domain_error(goal_clause, C), context(rules:set_goal_clauses/2, Msg))).

                 /*******************************
                 *            LOADING           *
                 *******************************/

%!  load_model(+Model, +File) is det.
%
%   Read the model file File as terms (never consulting it), check it and make its
%   vocabulary, trees and goal test Model's, replacing Model's old ones (the experience
%   stays). Every cell, action and label the trees and the goal test use must be one the
%   file declares. A damaged file raises `error(lead1_model_file(File, Line, Message), _)`
%   and changes nothing.
load_model(Model, File) :-
    must_be(atom, Model),
    absolute_file_name(File, Abs),
    (   exists_file(Abs)
    ->  true
    ;   model_error(File, 0, 'no such file')
    ),
    check_text(Abs, File),
    setup_call_cleanup(
        open(Abs, read, In, [encoding(utf8)]),
        read_clauses(In, File, Clauses),
        close(In)),
    classify(Clauses, File, Facts, Nexts, Others0),
    file_vocabulary(Facts, File, V),
    vocab_actions(V, Actions),
    vocab_labels(V, Labels),
    model_size(V, N),
    msort(Actions, Sorted),
    Ctx = ctx(File, N, Sorted, Labels),
    partition(is_fail_clause, Others0, FailClauses, Others),
    fail_terms(Ctx, FailClauses, FailTerms),
    goal_part(Others, File, GoalClauses),
    maplist(parse_next(Ctx), Nexts, Paths0),
    keysort(Paths0, Paths),
    group_pairs_by_key(Paths, ByCell),
    maplist(cell_tree(File), ByCell, Trees),
    foldl(goal_clause_part(Ctx), GoalClauses, parts([], []), parts(Terms0, Examples0)),
    reverse(Terms0, Terms),
    reverse(Examples0, Examples),
    % everything checked: replace
    set_model_vocabulary(Model, V),
    tree:set_model_trees(Model, Trees),
    install_goal(Model, Terms, Examples),
    install_fail(Model, V, FailTerms).

model_size(V, N) :-
    vocab_height(V, H), vocab_width(V, W), vocab_attributes(V, Ats),
    length(Ats, K),
    N is H*W + K.

goal_clause_part(Ctx, Line-C, Parts0, Parts) :-
    catch(classify_goal_clause(C, Parts0, Parts), error(domain_error(goal_clause, _), context(_, Msg)),
          ( Ctx = ctx(File, _, _, _), model_error(File, Line, Msg) )),
    (   C = (goal(_) :- _)
    ->  forall(goal_clause_label(C, L), check_label(Ctx, Line, L))
    ;   C = goal_example(_, _, _, P)
    ->  maplist(check_label(Ctx, Line), P)
    ;   true
    ).

model_error(File, Line, Message) :-
    throw(error(lead1_model_file(File, Line, Message), _)).

model_error(File, Line, Format, Args) :-
    format(atom(Message), Format, Args),
    model_error(File, Line, Message).

:- multifile prolog:message//1.
prolog:message(error(lead1_output(File, Reason), _)) -->
    [ '~w: cannot write model file: ~w'-[File, Reason] ].
prolog:message(error(lead1_model_file(File, Line, Message), _)) -->
    (   { Line > 0 }
    ->  [ '~w:~d: ~w'-[File, Line, Message] ]
    ;   [ '~w: ~w'-[File, Message] ]
    ).

%!  max_nesting(-Depth) is det.
%
%   The deepest bracket nesting a model file may have. A saved model nests a few levels
%   (a clause, a list of labels); read_term/3 recurses in C for every bracket, and a term
%   nested some ten thousand deep overflows the C stack, which under janus is a crash of
%   the whole process rather than an error. So the text is checked before it is read.
max_nesting(1000).

%   check_text(+Abs, +File): File's bytes are UTF-8 and nest brackets at most
%   max_nesting/1 deep outside quotes and comments; else a model_error with the line.
%   Bytes, not characters: every byte the scan looks at is ASCII, and a bad UTF-8
%   sequence is found here rather than warned about by the reader.
check_text(Abs, File) :-
    max_nesting(Max),
    setup_call_cleanup(
        open(Abs, read, In, [type(binary)]),
        ( stream_to_lazy_list(In, Bytes),   % read as scanned: memory of a block, not the file
          catch(once(scan(Bytes, code, 1, 0, Max)), scan_error(Line, Why),
                model_error(File, Line, Why)) ),
        close(In)).

%   scan(+Bytes, +State, +Line, +Depth, +Max): State is code, quote(Q), line_comment or
%   block_comment; throws scan_error(Line, Message)
scan([], State, Line, _, _) :-
    (   State = quote(_)
    ->  throw(scan_error(Line, 'a quoted text is not closed before the end of the file'))
    ;   true
    ).
scan([B|Bs], State, Line0, D0, Max) :-
    (   B =:= 0'\n -> Line is Line0 + 1 ; Line = Line0 ),
    (   B < 0x80
    ->  Rest = Bs
    ;   utf8_tail(B, N), length(Cont, N), append(Cont, Rest, Bs),
        maplist([C]>>(C >= 0x80, C =< 0xBF), Cont)
    ->  true
    ;   throw(scan_error(Line0, 'not UTF-8 text (a model file is UTF-8)'))
    ),
    scan_byte(State, B, Rest, Rest1, Line0, D0, D, State1, Max),
    scan(Rest1, State1, Line, D, Max).

utf8_tail(B, 1) :- B >= 0xC2, B =< 0xDF, !.
utf8_tail(B, 2) :- B >= 0xE0, B =< 0xEF, !.
utf8_tail(B, 3) :- B >= 0xF0, B =< 0xF4.

%   scan_byte(+State, +Byte, +Rest0, -Rest, +Line, +Depth0, -Depth, -State, +Max)
scan_byte(code, B, Rest0, Rest, Line, D0, D, State, Max) :-
    !,
    (   open_bracket(B)
    ->  D is D0 + 1, Rest = Rest0, State = code,
        (   D > Max
        ->  format(atom(Why), 'terms nested deeper than ~d brackets', [Max]),
            throw(scan_error(Line, Why))
        ;   true
        )
    ;   close_bracket(B)
    ->  D is max(0, D0 - 1), Rest = Rest0, State = code
    ;   D = D0,
        (   quote(B)
        ->  Rest = Rest0, State = quote(B)
        ;   B =:= 0'%
        ->  Rest = Rest0, State = line_comment
        ;   B =:= 0'/, Rest0 = [0'*|Rest]
        ->  State = block_comment
        ;   B =:= 0'0, Rest0 = [0''|R1]
        ->  State = code,                   % 0'c, 0'\c, 0''' : one character
            (   R1 = [0'\\, _|Rest] -> true
            ;   R1 = [0'', 0''|Rest] -> true
            ;   R1 = [_|Rest] -> true
            ;   Rest = R1
            )
        ;   Rest = Rest0, State = code
        )
    ).
scan_byte(quote(Q), B, Rest0, Rest, _, D, D, State, _) :-
    !,
    (   B =:= 0'\\, Rest0 = [_|Rest]
    ->  State = quote(Q)
    ;   B =:= Q
    ->  Rest = Rest0, State = code
    ;   Rest = Rest0, State = quote(Q)
    ).
scan_byte(line_comment, B, Rest, Rest, _, D, D, State, _) :-
    !,
    (   B =:= 0'\n -> State = code ; State = line_comment ).
scan_byte(block_comment, B, Rest0, Rest, _, D, D, State, _) :-
    (   B =:= 0'*, Rest0 = [0'/|Rest]
    ->  State = code
    ;   Rest = Rest0, State = block_comment
    ).

open_bracket(0'().
open_bracket(0'[).
open_bracket(0'{).
close_bracket(0')).
close_bracket(0']).
close_bracket(0'}).
quote(0'').
quote(0'").
quote(0'`).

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
classify([Line-T|Ts], File, Facts, Nexts, Others) :-
    (   var(T)
    ->  model_error(File, Line, 'a variable is not a clause')
    ;   T = (:- _)
    ->  model_error(File, Line, 'unexpected directive ~q', [T])
    ;   clause_head(T, Head),
        (   var(Head) ; \+ callable(Head) )
    ->  model_error(File, Line, 'not a clause: ~q', [T])
    ;   clause_head(T, Head),
        functor(Head, Name, Arity),
        vocabulary_fact(Name/Arity)
    ->  Facts = [Name-(Line-T)|Facts1],
        classify(Ts, File, Facts1, Nexts, Others)
    ;   clause_head(T, next(_, _, _, _))
    ->  Nexts = [Line-T|Nexts1],
        classify(Ts, File, Facts, Nexts1, Others)
    ;   Others = [Line-T|Others1],
        classify(Ts, File, Facts, Nexts, Others1)
    ).

vocabulary_fact(shape/2).
vocabulary_fact(actions/1).
vocabulary_fact(labels/1).
vocabulary_fact(attributes/1).
vocabulary_fact(wraps/1).

clause_head((H :- _), H) :- !.
clause_head(H, H).

%   file_vocabulary(+Facts, +File, -Vocab): the vocabulary the file declares: shape/2 and
%   either all of actions/1, labels/1, attributes/1, wraps/1 or none of them (a file
%   written before they existed: the paper's vocabulary)
file_vocabulary(Facts, File, V) :-
    findall(Line-T, member(shape-(Line-T), Facts), Shapes),
    file_shape(Shapes, File, H, W),
    Names = [actions, labels, attributes, wraps],
    maplist(named_fact(Facts, File), Names, Found),
    (   Found = [none, none, none, none]
    ->  paper_vocabulary(H, W, V)
    ;   nth1(I, Found, none)
    ->  nth1(I, Names, Missing),
        model_error(File, 0, 'no ~w/1 fact (a model file that declares its vocabulary has shape/2, actions/1, labels/1, attributes/1 and wraps/1)', [Missing])
    ;   maplist(fact_value(File), Names, Found, [As, Ls, Ats, Wr]),
        make_vocab([height(H), width(W), actions(As), labels(Ls), attributes(Ats),
                    wraps(Wr)], V)
    ).

named_fact(Facts, File, Name, Found) :-
    findall(Line-T, member(Name-(Line-T), Facts), Ts),
    (   Ts == []
    ->  Found = none
    ;   Ts = [One]
    ->  Found = One
    ;   Ts = [_, Line-_|_],
        model_error(File, Line, 'a second ~w/1 clause', [Name])
    ).

fact_value(File, Name, Line-T, Value) :-
    (   T =.. [Name, Value], fact_ok(Name, Value)
    ->  true
    ;   fact_form(Name, Form),
        model_error(File, Line, '~w must be a fact ~w, not ~q', [Name, Form, T])
    ).

fact_ok(actions, As) :- names_ok(As), As \== [].
fact_ok(labels, Ls) :- names_ok(Ls).
fact_ok(attributes, As) :- names_ok(As).
fact_ok(wraps, B) :- ( B == true ; B == false ).

names_ok(L) :-
    is_list(L), maplist(atom, L),
    sort(L, S), length(S, N), length(L, N).

fact_form(actions, 'actions(List) of one or more distinct atoms').
fact_form(labels, 'labels(List) of distinct atoms').
fact_form(attributes, 'attributes(List) of distinct atoms').
fact_form(wraps, 'wraps(true) or wraps(false)').

%   max_view_cells(-N): the most cells a model file's view may have; a larger one is a
%   damaged file, and every reader that walks the cells would hang on it
max_view_cells(10000).

file_shape([], File, _, _) :-
    model_error(File, 0, 'no shape(H, W) fact').
file_shape([Line-T], File, H, W) :-
    !,
    (   T = shape(H, W), integer(H), integer(W), H > 0, W > 0
    ->  max_view_cells(Max),
        (   H * W =< Max
        ->  true
        ;   model_error(File, Line, 'shape(~d, ~d): a view of at most ~d cells (the worlds are at most 50x50)', [H, W, Max])
        )
    ;   model_error(File, Line, 'shape must be a fact shape(H, W) of positive integers, not ~q', [T])
    ).
file_shape([_, Line-_|_], File, _, _) :-
    model_error(File, Line, 'a second shape/2 clause').

%   goal_part(+Others, +File, -GoalClauses): the goal test's clauses, those of the
%   predicates goal_support_predicate/1 names. Any other clause is an error.
goal_part(Others, File, GoalClauses) :-
    findall(PI, goal_support_predicate(PI), Reach),
    partition(defines_one_of(Reach), Others, Goal, Unknown),
    (   Unknown = [Line-C|_]
    ->  clause_head(C, H), functor(H, F, A),
        model_error(File, Line, 'unknown clause for ~q (a model file defines shape/2, actions/1, labels/1, attributes/1, wraps/1, next/4 and goal/1)', [F/A])
    ;   GoalClauses = Goal
    ).

defines_one_of(PIs, _-Clause) :-
    clause_head(Clause, Head),
    functor(Head, F, A),
    memberchk(F/A, PIs).

%   parse_next(+Ctx, +Line-Clause, -Cell-(Line-path(Tests, Leaf))): Ctx is
%   ctx(File, N, Actions, Labels), N the cells of a percept (grid and attributes) and
%   Actions in standard order
parse_next(Ctx, Line-Clause, Cell-(Line-path(Tests, Leaf))) :-
    Ctx = ctx(File, N, _, _),
    clause_head(Clause, next(Cell, ActArg, P, LabelArg)),
    (   Clause = (_ :- Body) -> body_list(Body, Goals) ; Goals = [] ),
    max_nesting(Max),
    (   length(Goals, Len), Len > Max
    ->  model_error(File, Line, 'a clause of ~d conditions: a tree is at most ~d deep', [Len, Max])
    ;   true
    ),
    (   integer(Cell), between(1, N, Cell)
    ->  true
    ;   model_error(File, Line, 'cell ~q is not a cell of the percept (1..~d)', [Cell, N])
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

body_list(B, _) :- var(B), !, fail.
body_list((A, B), Gs) :- !, body_list(A, G1), body_list(B, G2), append(G1, G2, Gs).
body_list(G, [G]).

parse_tests([], _, _, _, _, []).
parse_tests([G|Gs], Ctx, Line, P, A, Tests) :-
    Ctx = ctx(File, _, Actions, _),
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
    ;   model_error(File, Line, 'cannot read the condition ~q', [G])
    ),
    parse_tests(Rest, Ctx, Line, P, A, Tests1).

check_cell(ctx(File, N, _, _), Line, J) :-
    (   integer(J), between(1, N, J)
    ->  true
    ;   model_error(File, Line, '~q is not a cell of the percept (1..~d)', [J, N])
    ).

check_action(ctx(File, _, Actions, _), Line, A) :-
    (   memberchk(A, Actions)
    ->  true
    ;   model_error(File, Line, 'unknown action ~q: the file declares actions ~q', [A, Actions])
    ).

check_label(ctx(File, _, _, Labels), Line, L) :-
    (   memberchk(L, Labels)
    ->  true
    ;   model_error(File, Line, 'unknown label ~q: the file declares labels ~q', [L, Labels])
    ).

%   branch_tree(+File, +Cell, +Value-Paths, -Value-Tree) (a helper, not a lambda: a
%   compiled yall lambda would not see File and Cell)
branch_tree(File, Cell, V-Ps, V-Sub) :-
    paths_tree(Ps, File, Cell, Sub).

%   cell_tree(+File, +Cell-Paths, -Cell-Tree): the one tree whose paths are Paths.
cell_tree(File, Cell-Paths, Cell-Tree) :-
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
    maplist(branch_tree(File, Cell), Groups, Branches),
    (   OtherPaths == []
    ->  Other = none
    ;   paths_tree(OtherPaths, File, Cell, Other)
    ).


                 /*******************************
                 *        FAILURE TEST          *
                 *******************************/

%   The failure test (an epoch ended there without reward: lava) is induced like the
%   goal test, by goal.pl, in a store of its own named fail_store/2. A model file keeps
%   its rule as fail/1 clauses, in goal/1's literals, after the goal test (with the
%   support clauses when there is no goal test to bring them); its pairs are not kept.

%!  fail_store(+Model, -Store) is det.
%
%   The goal.pl store of Model's failure test (lead1/agents/lead1.py names it so too).
fail_store(Model, Store) :-
    atom_concat(Model, '_fail', Store).

write_fail(Out, Model, GoalRule) :-
    fail_store(Model, Store),
    (   catch(goal:goal_rule_terms(Store, Terms), _, Terms = none),
        Terms \== none
    ->  format(Out, '~n%  Failure test: fail(Percept) holds where an epoch ended without reward.~n~n', []),
        forall(member(T, Terms),
               ( goal_clause(T, (goal(P) :- B)) -> portray_clause(Out, (fail(P) :- B))
               ; portray_clause(Out, fail(_)) )),
        (   GoalRule == []
        ->  forall(support_clause(C), portray_clause(Out, C))
        ;   true
        )
    ;   true
    ).

is_fail_clause(_-C) :-
    clause_head(C, H), nonvar(H), functor(H, fail, 1).

%   fail_terms(+Ctx, +LineClauses, -Terms): the fail/1 clauses read as goal.pl's rule
%   terms (checked as goal/1 clauses are).
fail_terms(_, [], none) :- !.
fail_terms(Ctx, LineClauses, Terms) :-
    maplist([Line-C, Line-G]>>( C = (fail(P) :- B) -> G = (goal(P) :- B) ; G = goal(_) ),
            LineClauses, GoalLike),
    foldl(goal_clause_part(Ctx), GoalLike, parts([], []), parts(Terms0, _)),
    reverse(Terms0, Terms).

install_fail(_, _, none) :- !.
install_fail(Model, V, Terms) :-
    fail_store(Model, Store),
    set_model_vocabulary(Store, V),
    goal:set_goal_rule_terms(Store, Terms).
