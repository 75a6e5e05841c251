:- module(model_write,
          [ save_model/2                % +Model, +File
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(error)).
:- use_module(library(yall)).
:- use_module(library(assoc)).
:- use_module('../vocabulary').
:- use_module('../learner/tree', []).
:- use_module(next_clauses, [tree_next_clauses/4]).
:- use_module(goal_clauses, [goal_clauses/2, goal_example_clauses/2, goal_clause_label/2,
                             fail_clauses/3]).

/** <module> Model files: writing one

save_model/2 writes a world model (its vocabulary, one tree per cell, the goal and
failure tests) as a model file (docs/formats.md): plain Prolog that loads in `swipl`
with nothing else of the project. Every clause is a term written by portray_clause/3,
the one writer of the file's atoms: an action or label is quoted wherever writeq would
quote it (an operator such as `:-` or `-`, a name with spaces or control characters),
so that the file reads back, in plain swipl and in model_file/read.pl, as written.
Only the comments are formatted text.
*/

:- det(save_model/2).

%!  save_model(+Model, +File) is det.
%
%   Write Model's vocabulary, trees and goal test to File as a model file, in place.
%   Making it whole or not at all is the caller's: lead1/model/world_model.py gives a
%   temporary file of lead1/outputs.py, renamed over the target once written (one
%   temporary file, never a temporary of a temporary). Raises an error if Model has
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
    (   Rule == [] -> HasGoal = false ; HasGoal = true ),
    fail_clauses(Model, HasGoal, Fail),
    declare_used(V0, Pairs, Rule, Examples, V),
    absolute_file_name(File, Abs),
    catch(write_file(Abs, write_model(Model, V, Pairs, Rule, Examples, Fail)), E,
          output_error(E, File)).

%   write_file(+Abs, :Write): call(Write, Stream) on Abs, opened for writing
write_file(Abs, Write) :-
    setup_call_cleanup(open(Abs, write, Out, [encoding(utf8)]),
                       call(Write, Out),
                       close(Out)).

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

%   add_new(+Used, +Known, -All): Known, then the elements of Used it lacks in order of
%   first use; the ones seen kept in an assoc (a list scanned per element would make
%   saving a model with many labels quadratic in them)
add_new(Used, Known, All) :-
    empty_assoc(Seen0),
    foldl(seen, Known, Seen0, Seen),
    new_in_order(Used, Seen, New),
    append(Known, New, All).

seen(X, S0, S) :- put_assoc(X, S0, true, S).

new_in_order([], _, []).
new_in_order([X|Xs], Seen, New) :-
    (   get_assoc(X, Seen, _)
    ->  New = New1, Seen1 = Seen
    ;   New = [X|New1], put_assoc(X, Seen, true, Seen1)
    ),
    new_in_order(Xs, Seen1, New1).

%   tree_uses(+Tree, ?Kind, -Value): an action or label that Tree tests or predicts
tree_uses(leaf(class(L)), label, L).
tree_uses(split(Attr, Branches, Other), Kind, V) :-
    (   member(V0-_, Branches),
        ( Attr == action -> Kind = action ; Kind = label ),
        V = V0
    ;   member(_-Sub, Branches), tree_uses(Sub, Kind, V)
    ;   Other \== none, tree_uses(Other, Kind, V)
    ).

write_model(Model, V, Pairs, Rule, Examples, Fail, Out) :-
    vocab_height(V, H), vocab_width(V, W),
    vocab_actions(V, Actions), vocab_labels(V, Labels),
    vocab_attributes(V, Attributes), vocab_wraps(V, Wraps),
    write_header(Out, Model, V, Pairs),
    portray_clause(Out, shape(H, W)),
    portray_clause(Out, actions(Actions)),
    portray_clause(Out, labels(Labels)),
    portray_clause(Out, attributes(Attributes)),
    portray_clause(Out, wraps(Wraps)),
    msort(Actions, Sorted),
    N is H*W,
    forall(member(Cell-Tree, Pairs), write_cell(Out, W, N, Attributes, Sorted, Cell, Tree)),
    (   Rule == []
    ->  true
    ;   format(Out, '~n%  Goal test: goal(Percept) holds in the goal percepts.~n~n', []),
        forall(member(C, Rule), portray_clause(Out, C))
    ),
    (   Examples == []
    ->  true
    ;   format(Out, '~n%  The <percept, reward> pairs the goal test was induced from.~n~n', []),
        forall(member(C, Examples), portray_clause(Out, C))
    ),
    (   Fail == []
    ->  true
    ;   format(Out, '~n%  Failure test: fail(Percept) holds where an epoch ended without reward.~n~n', []),
        forall(member(C, Fail), portray_clause(Out, C))
    ).

%   write_header(+Out, +Model, +Vocab, +Pairs): the comment that opens the file
write_header(Out, Model, V, Pairs) :-
    vocab_height(V, H), vocab_width(V, W),
    vocab_actions(V, Actions), vocab_attributes(V, Attributes),
    N is H*W,
    length(Attributes, K),
    Size is N + K,
    Agent is (H // 2)*W + W // 2 + 1,
    (   memberchk(right, Actions) -> Example = right ; Actions = [Example|_] ),
    length(Pairs, NTrees),
    format(Out, '%  LEAD1 world model ~q: learned action definitions, as plain Prolog.~n', [Model]),
    format(Out, '%~n', []),
    (   N =:= 0
    ->  % a model of attributes alone (a Boolean network's variables): no grid, no agent
        format(Out, '%  No grid: a percept is the ~d attributes below, cells 1..~d.~n',
               [K, K])
    ;   format(Out, '%  View: ~d rows x ~d columns; cells 1..~d row by row (cell 1 top left);~n',
               [H, W, N]),
        format(Out, '%  the agent\'s cell is ~d.~n', [Agent])
    ),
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
    Opts = [quoted(true), numbervars(true), spacing(next_argument)],
    format(Out, '%      ?- ~W.          % one cell~n',
           [next(Agent, Example, '$VAR'('Percept'), '$VAR'('Label')), Opts]),
    format(Out, '%      ?- ~W.   % the whole percept~n',
           [findall('$VAR'('C')-'$VAR'('L'),
                    next('$VAR'('C'), Example, '$VAR'('Percept'), '$VAR'('L')),
                    '$VAR'('Next')), Opts]),
    format(Out, '%      ?- listing(next/4).~n', []),
    format(Out, '%  Written by lead1 (lead1 rules show/diff read it); lead1 checks it on load.~n~n', []).

write_cell(Out, W, N, Attributes, Actions, Cell, Tree) :-
    (   Cell > N
    ->  I is Cell - N,
        nth1(I, Attributes, Name),
        format(Out, '~n% cell ~d (attribute ~q)~n', [Cell, Name])
    ;   Row is (Cell - 1) // W + 1,
        Col is (Cell - 1) mod W + 1,
        format(Out, '~n% cell ~d (row ~d, column ~d)~n', [Cell, Row, Col])
    ),
    tree_next_clauses(Cell, Tree, Actions, Clauses),
    forall(member(C-Bindings, Clauses),
           portray_clause(Out, C, [variable_names(Bindings)])).
