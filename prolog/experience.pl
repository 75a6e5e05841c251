/*  LEAD1 experience store: the <o_t, a_t, o_t+1> triples a world model is learned from.
*/
:- module(experience,
          [ add_transition/5,           % +Model, +Percept, +Action, +Next, -New
            add_transitions/3,          % +Model, +Triples, -Added
            add_shared_transitions/4,   % +Model, +Percepts, +Triples, -Added
            clear_experience/1,         % +Model
            transition_count/2,         % +Model, -N
            experience_state/3,         % +Model, -Generation, -Count
            experience_instance/5,      % ?Model, ?Id, ?Percept, ?Action, ?Next (compounds)
            experience_triples/2,       % +Model, -Triples (lists, for Python)
            experience_slice/4,         % +Model, +From, +To, -Triples
            experience_shared_slice/5,  % +Model, +From, +To, -Percepts, -Triples
            experience_width/2          % +Model, -Cells
          ]).
:- use_module(library(error)).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(yall)).

/** <module> The experience store: transition triples as facts

One store per model (a model is named by an atom). Every <percept, action, next percept>
triple the agent lives through is kept as a fact `exp_inst(Model, Id, P, A, N)`, with the
percepts P and N as compounds `p(L1, ..., Ln)` (so a learner reaches cell J by arg/3) and
Id counting 1, 2, ... in order of arrival. Identical triples are stored once. The world is
deterministic, so the same percept and action followed by a different next percept is a
contradiction and raises

    error(lead1_contradiction(Percept, Action, OldNext, Next), _)

(the lists; OldNext is the stored one). Every model also has a generation number, bumped
by clear_experience/1, so that learners holding derived data (bitsets, caches) can tell
that the store under them changed.
*/

:- dynamic
    exp_inst/5,                         % Model, Id, P, A, N
    exp_key/3,                          % Model, Hash of (P, A), Id
    exp_count/2,                        % Model, Count
    exp_gen/2,                          % Model, Generation
    exp_width/2.                        % Model, number of percept cells

%!  add_transition(+Model:atom, +Percept:list(atom), +Action:atom, +Next:list(atom),
%!                 -New:boolean) is det.
%
%   Store the triple <Percept, Action, Next> in Model's experience. New is `true` if it
%   was not stored before, `false` if the identical triple was. Raises a
%   `lead1_contradiction` error if Percept and Action were stored with another Next, a
%   type error for non-atoms, and a domain error for a percept whose length differs from
%   the model's first one (or from Next's).
add_transition(Model, Percept, Action, Next, New) :-
    must_be(atom, Model),
    atom_list(Percept),
    must_be(atom, Action),
    atom_list(Next),
    length(Percept, Len),
    length(Next, LenN),
    (   LenN =:= Len
    ->  true
    ;   domain_error(next_percept_of_length(Len), Next)
    ),
    (   Len > 0 -> true ; domain_error(non_empty_percept, Percept) ),
    (   exp_width(Model, W)
    ->  (   W =:= Len -> true ; domain_error(percept_of_length(W), Percept) )
    ;   assertz(exp_width(Model, Len))
    ),
    P =.. [p|Percept],
    N =.. [p|Next],
    term_hash(k(P, Action), Hash),
    (   exp_key(Model, Hash, Id0),
        exp_inst(Model, Id0, P, Action, N0)
    ->  (   N0 == N
        ->  New = false
        ;   N0 =.. [p|OldNext],
            throw(error(lead1_contradiction(Percept, Action, OldNext, Next), _))
        )
    ;   next_id(Model, Id),
        assertz(exp_inst(Model, Id, P, Action, N)),
        assertz(exp_key(Model, Hash, Id)),
        New = true
    ).

%   atom_list(@List): must_be(list(atom), List), checking the distinct elements only: a
%   percept of 1,370 cells has a handful of labels, and must_be/2's walk of every
%   element was a third of storing 3,000 such triples (`lead1 learn` on FourRooms)
atom_list(List) :-
    is_list(List),
    sort(List, Distinct),
    maplist(atom, Distinct),
    !.
atom_list(List) :-
    must_be(list(atom), List).

%!  add_transitions(+Model:atom, +Triples:list, -Added:integer) is det.
%
%   add_transition/5 for every `[Percept, Action, Next]` of Triples in order; Added is
%   the number of triples that were new. Stops at the first error (the triples before it
%   stay stored).
add_transitions(Model, Triples, Added) :-
    must_be(list, Triples),
    foldl(add_triple(Model), Triples, 0, Added).

add_triple(Model, T, A0, A) :-
    (   T = [P, Ac, N] -> true ; type_error(transition_triple, T) ),
    add_transition(Model, P, Ac, N, New),
    (   New == true -> A is A0 + 1 ; A = A0 ).

%!  add_shared_transitions(+Model:atom, +Percepts:list, +Triples:list, -Added:integer) is det.
%
%   add_transitions/3 for triples `[I, Action, J]` whose percepts are the I-th and J-th
%   (0-based) of Percepts: a caller hands each distinct percept over once. A step's
%   next percept is the following step's percept, so plain triples carry most percepts
%   twice (8 million values for 3,000 steps of 37x37 views, half of them repeats).
add_shared_transitions(Model, Percepts, Triples, Added) :-
    must_be(list, Percepts),
    must_be(list, Triples),
    compound_name_arguments(Table, percepts, Percepts),
    foldl(add_shared_triple(Model, Table), Triples, 0, Added).

add_shared_triple(Model, Table, T, A0, A) :-
    (   T = [I, Ac, J], shared_percept(Table, I, P), shared_percept(Table, J, N)
    ->  true
    ;   type_error(shared_transition_triple, T)
    ),
    add_transition(Model, P, Ac, N, New),
    (   New == true -> A is A0 + 1 ; A = A0 ).

shared_percept(Table, I, P) :-
    integer(I),
    I >= 0,
    I1 is I + 1,
    arg(I1, Table, P).

next_id(Model, Id) :-
    (   retract(exp_count(Model, C0)) -> true ; C0 = 0 ),
    Id is C0 + 1,
    assertz(exp_count(Model, Id)).

%!  clear_experience(+Model:atom) is det.
%
%   Forget every triple of Model and bump its generation.
clear_experience(Model) :-
    must_be(atom, Model),
    retractall(exp_inst(Model, _, _, _, _)),
    retractall(exp_key(Model, _, _)),
    retractall(exp_count(Model, _)),
    retractall(exp_width(Model, _)),
    (   retract(exp_gen(Model, G0)) -> true ; G0 = 0 ),
    G is G0 + 1,
    assertz(exp_gen(Model, G)).

%!  transition_count(+Model:atom, -N:integer) is det.
%
%   The number of distinct triples stored for Model (0 for an unknown model).
transition_count(Model, N) :-
    (   exp_count(Model, N0) -> N = N0 ; N = 0 ).

%!  experience_state(+Model:atom, -Generation:integer, -Count:integer) is det.
%
%   Generation changes whenever the store is cleared; Count is transition_count/2. Ids
%   1..Count are the stored instances.
experience_state(Model, Gen, Count) :-
    (   exp_gen(Model, G0) -> Gen = G0 ; Gen = 0 ),
    transition_count(Model, Count).

%!  experience_instance(?Model, ?Id, ?Percept:compound, ?Action, ?Next:compound) is nondet.
%
%   The stored instances, percepts as compounds `p(L1, ..., Ln)`.
experience_instance(Model, Id, P, A, N) :-
    exp_inst(Model, Id, P, A, N).

%!  experience_triples(+Model:atom, -Triples:list) is det.
%
%   All stored triples in order of arrival, each as a list `[Percept, Action, Next]` of
%   plain lists and atoms (what janus can hand to Python).
experience_triples(Model, Triples) :-
    findall([PL, A, NL],
            ( exp_inst(Model, _, P, A, N), P =.. [_|PL], N =.. [_|NL] ),
            Triples).

%!  experience_slice(+Model:atom, +From:integer, +To:integer, -Triples:list) is det.
%
%   The stored triples with ids From..To (as experience_triples/2 gives them), for a
%   caller that takes a big store a slice at a time: one list of all 3,000 triples of
%   37x37 views is 8 million atoms, and as many strings in Python at once.
experience_slice(Model, From, To, Triples) :-
    must_be(integer, From),
    must_be(integer, To),
    findall([PL, A, NL],
            ( between(From, To, Id), exp_inst(Model, Id, P, A, N),
              P =.. [_|PL], N =.. [_|NL] ),
            Triples).

%!  experience_shared_slice(+Model:atom, +From:integer, +To:integer, -Percepts:list,
%!                          -Triples:list) is det.
%
%   experience_slice/4 with each distinct percept of the slice once: Percepts the
%   distinct percepts (lists) in order of first appearance, Triples `[I, Action, J]`
%   with I and J their 0-based positions (add_shared_transitions/4's form).
experience_shared_slice(Model, From, To, Percepts, Triples) :-
    must_be(integer, From),
    must_be(integer, To),
    findall(P-A-N, ( between(From, To, Id), exp_inst(Model, Id, P, A, N) ), Insts),
    empty_assoc(Seen0),
    foldl(shared_triple, Insts, Triples, s(Seen0, 0, []), s(_, _, RevPs)),
    reverse(RevPs, Percepts).

shared_triple(P-A-N, [I, A, J], S0, S) :-
    percept_index(P, I, S0, S1),
    percept_index(N, J, S1, S).

%   percept_index(+P, -I, +S0, -S): P's position among the percepts met so far, keyed
%   by its hash (colliding percepts compared whole), its list added if it is new
percept_index(P, I, s(Seen0, N0, Ps0), S) :-
    term_hash(P, H),
    (   get_assoc(H, Seen0, Known), memberchk(P-I, Known)
    ->  S = s(Seen0, N0, Ps0)
    ;   ( get_assoc(H, Seen0, Known0) -> true ; Known0 = [] ),
        I = N0,
        N is N0 + 1,
        put_assoc(H, Seen0, [P-I|Known0], Seen),
        P =.. [_|PL],
        S = s(Seen, N, [PL|Ps0])
    ).

%!  experience_width(+Model:atom, -Cells:integer) is det.
%
%   The number of percept cells of Model's triples (0 if none is stored).
experience_width(Model, W) :-
    (   exp_width(Model, W0) -> W = W0 ; W = 0 ).

:- multifile prolog:error_message//1.

prolog:error_message(lead1_contradiction(P, A, Old, New)) -->
    [ 'contradictory transitions: percept ~q with action ~q was followed by ~q and by ~q'-
      [P, A, Old, New] ].
