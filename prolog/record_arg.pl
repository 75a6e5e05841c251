/*  Named record fields at the cost of arg/3.
*/
:- module(record_arg,
          [ record_arg_expansion/2      % +Goal, -Expanded
          ]).
:- use_module(library(record)).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(yall)).

/** <module> Record field access compiled to arg/3

library(record) gives a record `:- record ctx(cell, ...)` named accessors such as
ctx_cell(Ctx, Cell) and nb_set_cell_of_ctx(Cell, Ctx), but they are ordinary predicates:
a call that unifies the whole record in its head. In the learner's inner loop that is an
order of magnitude slower than arg/3 (measured: 1.5-2.4 s against 0.11 s for a million
iterations of three field reads), so a module that reads records in a hot loop expands
the accessor calls into arg/3 and nb_setarg/3 at compile time:

    :- use_module(record_arg).
    goal_expansion(G, E) :- record_arg_expansion(G, E).

The source names every field; the compiled code is that of positional access. The
accessor predicates still exist (for the toplevel, tests and meta-calls).

A record made from a literal field list, make_<c>([f1(V1), ...], R), is expanded too,
into the term itself (R = c(...), the fields not listed their declared defaults):
library(record)'s make_<c>/2 sets the fields one at a time, each a copy of the whole
record (a context of 23 fields made per cell of a learn). Only records without typed
fields are expanded (a type is a check make_<c>/2 makes).
*/

%!  record_arg_expansion(+Goal, -Expanded) is semidet.
%
%   Expanded is arg(I, R, V) for Goal = <c>_<field>(R, V), or nb_setarg(I, R, V) for Goal
%   = nb_set_<field>_of_<c>(V, R), where <c> is a record visible in the module being
%   compiled (declared there, or its accessor imported from the declaring module) and
%   <field> its I-th field.
record_arg_expansion(Goal, Expanded) :-
    compound(Goal),
    compound_name_arguments(Goal, Name, [A1, A2]),
    prolog_load_context(module, M),
    current_record(Cons, RM:Def),
    (   atom_concat(make_, Cons, Name),
        literal_fields(A1)
    ->  visible(M, RM, Name),
        made_record(Def, A1, Term),
        Expanded = (A2 = Term)
    ;   atom_concat(Cons, '_', Prefix),
        atom_concat(Prefix, Field, Name),
        field_index(Def, Field, I)
    ->  Expanded = arg(I, A1, A2)
    ;   atom_concat('nb_set_', Rest, Name),
        atom_concat('_of_', Cons, Suffix),
        atom_concat(Field, Suffix, Rest),
        field_index(Def, Field, I)
    ->  Expanded = nb_setarg(I, A2, A1)
    ),
    visible(M, RM, Name),
    !.

field_index(Def, Field, I) :-
    arg(I, Def, Spec),
    field_name(Spec, Field),
    !.

field_name(Name=_, N) :- !, field_name(Name, N).
field_name(Name:_, N) :- !, N = Name.
field_name(Name, Name).

visible(M, M, _) :- !.
visible(M, RM, Name) :-
    functor(Head, Name, 2),
    predicate_property(M:Head, imported_from(RM)),
    !.

%   literal_fields(+Fields): a proper list of Name(Value) terms, no name twice
literal_fields(Fields) :-
    is_list(Fields),
    maplist([F, N]>>(compound(F), compound_name_arity(F, N, 1)), Fields, Names),
    sort(Names, Set),
    length(Names, L), length(Set, L).

%   made_record(+Def, +Fields, -Term): the record Fields make (make_<c>/2), every field
%   not among them its default (a fresh variable if it has none); fails if a field has
%   a type or a name of Fields is not a field
made_record(Def, Fields, Term) :-
    functor(Def, Cons, Arity),
    functor(Term, Cons, Arity),
    forall(member(F, Fields),
           ( compound_name_arguments(F, N, [_]), field_index(Def, N, _) )),
    made_args(1, Arity, Def, Fields, Term).

made_args(I, Arity, Def, Fields, Term) :-
    (   I > Arity
    ->  true
    ;   arg(I, Def, Spec),
        untyped(Spec, Field, Default),
        (   compound_name_arguments(F, Field, [V]),
            memberchk(F, Fields)
        ->  arg(I, Term, V)
        ;   Default = default(D)
        ->  arg(I, Term, D)
        ;   true
        ),
        I1 is I + 1,
        made_args(I1, Arity, Def, Fields, Term)
    ).

untyped(Name=D, Name, default(D)) :- !, atom(Name).
untyped(Name, Name, none) :- atom(Name).
