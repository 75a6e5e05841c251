:- module(goal_clauses,
          [ goal_clauses/2,             % +Model, -Clauses
            goal_example_clauses/2,     % +Model, -Clauses
            set_goal_clauses/2,         % +Model, +Clauses
            goal_support_predicate/1,   % ?Name/Arity
            support_clause/1,           % ?Clause
            goal_clause_label/2,        % +Clause, -Label
            classify_goal_clause/3,     % +Clause, +Parts0, -Parts
            install_goal/3,             % +Model, +Terms, +Examples
            fail_store/2,               % +Model, -Store
            fail_clauses/3,             % +Model, +HasGoalTest, -Clauses
            fail_goal_clause/2,         % +FailClause, -GoalClause
            install_fail/3              % +Model, +Vocab, +Terms
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(yall)).
:- use_module(library(error)).
:- use_module(library(prolog_code), [comma_list/2]).
:- use_module('../vocabulary', [set_model_vocabulary/2]).
:- use_module('../goal', []).
:- use_module(errors, [term_text/2]).

/** <module> Model files: the goal and failure tests as clauses, and back

The goal test (goal.pl) is kept in a model file as goal/1 clauses, one per disjunct of
its rule, each body the rule's literals with the percept as first argument
(`goal(P) :- near(P, tree, 1), at(P, 0, 1, rock)`), then the support predicates they
call (goal_support_predicate/1; they need only the file's shape/2), and the stored
<percept, reward> pairs as goal_example(H, W, Reward, Percept) facts. The failure test
(an epoch ended there without reward: lava) is induced like the goal test, in a store
of its own (fail_store/2), and kept as fail/1 clauses in the same literals; its pairs
are not kept.

The clauses are terms, generic over the literals: a literal `F(Args...)` of goal.pl's
rule terms is the goal `F(P, Args...)`, and any literal goal:goal_literal/1 accepts
reads back. Writing them (portray_clause/3) is the caller's.
*/

:- det(goal_clauses/2).
:- det(goal_example_clauses/2).
:- det(set_goal_clauses/2).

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

%!  support_clause(?Clause) is nondet.
%
%   The support clauses: what goal/1 calls. They need shape(H, W) from the model file,
%   and compute the offsets and distances of goal.pl (its module header) over the grid
%   cells only (a percept's attribute values after them are no cells of the view).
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
    ;   maplist(rule_clause(goal), Terms, GoalClauses),
        findall(C, support_clause(C), Support),
        append(GoalClauses, Support, Clauses)
    ).

%   rule_clause(+Name, +Term, -Clause): one disjunct of a rule as a Name/1 clause
rule_clause(Name, [], Fact) :- !,
    functor(Fact, Name, 1).
rule_clause(Name, Term, (Head :- Body)) :-
    Head =.. [Name, P],
    maplist(lit_goal(P), Term, Goals),
    comma_list(Body, Goals).

lit_goal(P, T, G) :-
    T =.. [F|Args],
    G =.. [F, P|Args].

%!  goal_clause_label(+Clause, -Label) is nondet.
%
%   A label that the goal/1 clause Clause's literals name.
goal_clause_label((goal(_) :- Body), L) :-
    nonvar(Body),
    comma_list(Body, Goals),
    member(G, Goals),
    nonvar(G),
    G =.. [F, _|Args],
    literal_label(F, Args, L).

literal_label(at, [_, _, L], L).
literal_label(F, [L, _], L) :- memberchk(F, [near, within, none_within]).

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

%!  install_goal(+Model, +Terms, +Examples) is det.
%
%   Make Terms (goal.pl's rule terms; [] for none) Model's goal rule and Examples
%   (goal_example/4 facts; [] keeps the stored pairs) its stored pairs.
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

%!  classify_goal_clause(+Clause, +Parts0, -Parts) is det.
%
%   Parts0 `parts(Terms, Examples)` (each in reverse order) with Clause added: a goal/1
%   clause to the rule terms, a goal_example/4 fact to the examples, a support clause to
%   neither. Anything else raises `domain_error(goal_clause, Clause)`.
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
    (   nonvar(Body)
    ->  comma_list(Body, Goals)
    ;   bad_goal_clause(C, 'the body must be a conjunction of literals')
    ),
    maplist(parse_literal(C, P), Goals, Term).

parse_literal(C, P, G, T) :-
    (   nonvar(G),
        G =.. [F, P1|Args], P1 == P,
        T =.. [F|Args],
        goal:goal_literal(T)
    ->  true
    ;   term_text(G, Text),
        format(string(Msg),
               "literal ~w is not near(P, L, D), within(P, L, D), none_within(P, L, D) or at(P, DR, DC, L)",
               [Text]),
        bad_goal_clause(C, Msg)
    ).

bad_goal_clause(C, Why) :-
    term_text(C, Text),
    format(string(Msg), "goal test clause ~w: ~w", [Text, Why]),
    throw(error(domain_error(goal_clause, C), context(rules:set_goal_clauses/2, Msg))).

                 /*******************************
                 *        FAILURE TEST          *
                 *******************************/

%!  fail_store(+Model, -Store) is det.
%
%   The goal.pl store of Model's failure test (lead1/agents/lead1.py names it so too).
fail_store(Model, Store) :-
    atom_concat(Model, '_fail', Store).

%!  fail_clauses(+Model, +HasGoalTest:boolean, -Clauses:list) is det.
%
%   Model's failure test as fail/1 clauses, with the support clauses when the file has
%   no goal test to bring them (HasGoalTest false); [] when Model has none.
fail_clauses(Model, HasGoalTest, Clauses) :-
    fail_store(Model, Store),
    (   catch(goal:goal_rule_terms(Store, Terms), _, Terms = none),
        Terms \== none
    ->  maplist(rule_clause(fail), Terms, FailClauses),
        (   HasGoalTest == true
        ->  Clauses = FailClauses
        ;   findall(C, support_clause(C), Support),
            append(FailClauses, Support, Clauses)
        )
    ;   Clauses = []
    ).

%!  fail_goal_clause(+FailClause, -GoalClause) is det.
%
%   A fail/1 clause as the goal/1 clause of the same literals (read as goal/1 clauses are).
fail_goal_clause(C, G) :-
    (   nonvar(C), C = (fail(P) :- B)
    ->  G = (goal(P) :- B)
    ;   G = goal(_)
    ).

%!  install_fail(+Model, +Vocab, +Terms) is det.
%
%   Make Terms (goal.pl's rule terms, or none) Model's failure test.
install_fail(_, _, none) :- !.
install_fail(Model, V, Terms) :-
    fail_store(Model, Store),
    set_model_vocabulary(Store, V),
    goal:set_goal_rule_terms(Store, Terms).
