:- module(model_read,
          [ load_model/2                % +Model, +File
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(error)).
:- use_module(library(yall)).
:- use_module('../vocabulary').
:- use_module('../learner/tree', []).
:- use_module(errors, [model_error/3, model_error/4, term_text/2]).
:- use_module(scan, [check_text/2]).
:- use_module(next_clauses, [next_clause_path/3, paths_tree/3, check_label/3,
                             reserved_label/1]).
:- use_module(goal_clauses, [goal_support_predicate/1, classify_goal_clause/3,
                             goal_clause_label/2, install_goal/3, fail_goal_clause/2,
                             install_fail/3]).

/** <module> Model files: reading one back

load_model/2 reads a model file (docs/formats.md, written by model_file/write.pl) *as
terms*: it is never consulted into the project, so no code in it runs. The bytes are
scanned first (model_file/scan.pl), then every clause is read, classified (vocabulary
facts, next/4, the goal and failure tests) and checked: every cell, action and label
against the file's own vocabulary. Only when everything is checked are the model's
vocabulary, trees and tests replaced. A file without the vocabulary facts after shape/2
(written before they existed) is read with the paper's vocabulary.
*/

:- det(load_model/2).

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
    Ctx = ctx(File, N, Sorted, Labels, Actions),
    partition(is_fail_clause, Others0, FailClauses, Others),
    fail_terms(Ctx, FailClauses, FailTerms),
    goal_part(Others, File, GoalClauses),
    maplist(next_clause_path(Ctx), Nexts, Paths0),
    keysort(Paths0, Paths),
    group_pairs_by_key(Paths, ByCell),
    maplist(paths_tree(File), ByCell, Trees),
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
    catch(classify_goal_clause(C, Parts0, Parts),
          error(domain_error(goal_clause, _), context(_, Msg)),
          ( Ctx = ctx(File, _, _, _, _), model_error(File, Line, Msg) )),
    (   C = (goal(_) :- _)
    ->  forall(goal_clause_label(C, L), check_label(Ctx, Line, L))
    ;   C = goal_example(_, _, _, P)
    ->  maplist(check_label(Ctx, Line), P)
    ;   true
    ).

%   read_clauses(+In, +File, -Clauses): Line-Term pairs, in file order. A term
%   `end_of_file` before the end of the text is refused: a reader (swipl's consult, this
%   one) would silently drop every clause after it.
read_clauses(In, File, Clauses) :-
    read_clause_term(In, File, Line, T),
    (   T == end_of_file
    ->  (   at_end(In)
        ->  Clauses = []
        ;   model_error(File, Line, 'end_of_file before the end of the file: the clauses after it would be lost')
        )
    ;   Clauses = [Line-T|Rest],
        read_clauses(In, File, Rest)
    ).

read_clause_term(In, File, Line, T) :-
    catch(read_term(In, T, [term_position(Pos), syntax_errors(error)]), E,
          read_error(E, File)),
    stream_position_data(line_count, Pos, Line).

%   at_end(+In): nothing but layout and comments is left in In (the end_of_file read
%   was the real end, or a literal `end_of_file.` followed by nothing else)
at_end(In) :-
    stream_property(In, end_of_stream(E)),
    E \== not,
    !.
at_end(In) :-
    read_term(In, T, [syntax_errors(quiet)]),
    T == end_of_file,
    stream_property(In, end_of_stream(E)),
    E \== not.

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
    ->  term_text(T, Text),
        model_error(File, Line, 'unexpected directive ~w', [Text])
    ;   clause_head(T, Head),
        (   var(Head) ; \+ callable(Head) )
    ->  term_text(T, Text),
        model_error(File, Line, 'not a clause: ~w', [Text])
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
    ;   Name == labels, T = labels(Ls), is_list(Ls), reserved_label(R), memberchk(R, Ls)
    ->  model_error(File, Line, 'the label ~q is reserved (it stands for "no prediction"): rename it', [R])
    ;   fact_form(Name, Form),
        term_text(T, Text),
        model_error(File, Line, '~w must be a fact ~w, not ~w', [Name, Form, Text])
    ).

fact_ok(actions, As) :- names_ok(As), As \== [].
fact_ok(labels, Ls) :- names_ok(Ls), \+ ( reserved_label(R), memberchk(R, Ls) ).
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
    ;   term_text(T, Text),
        model_error(File, Line, 'shape must be a fact shape(H, W) of positive integers, not ~w', [Text])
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
        term_text(F/A, Text),
        model_error(File, Line, 'unknown clause for ~w (a model file defines shape/2, actions/1, labels/1, attributes/1, wraps/1, next/4 and goal/1)', [Text])
    ;   GoalClauses = Goal
    ).

defines_one_of(PIs, _-Clause) :-
    clause_head(Clause, Head),
    functor(Head, F, A),
    memberchk(F/A, PIs).

is_fail_clause(_-C) :-
    clause_head(C, H), nonvar(H), functor(H, fail, 1).

%   fail_terms(+Ctx, +LineClauses, -Terms): the fail/1 clauses read as goal.pl's rule
%   terms (checked as goal/1 clauses are); none without any
fail_terms(_, [], none) :- !.
fail_terms(Ctx, LineClauses, Terms) :-
    maplist([Line-C, Line-G]>>fail_goal_clause(C, G), LineClauses, GoalLike),
    foldl(goal_clause_part(Ctx), GoalLike, parts([], []), parts(Terms0, _)),
    reverse(Terms0, Terms).
