:- use_module('../experience').
:- use_module('../learner/tree').
:- use_module('../learner/tree_index').
:- use_module('../learner/tree_node').
:- use_module('../lead1_api', []).
:- use_module(library(lists)).
:- use_module(library(random)).
:- use_module(library(apply)).

:- begin_tests(tree_index).

random_pick(Ls, V) :- random_member(V, Ls).

random_store(M, Seed, NCells, NInst) :-
    clear_experience(M), clear_model(M),
    set_random(seed(Seed)),
    forall(between(1, NInst, _),
           ( length(P, NCells), maplist([V]>>random_member(V, [p, q, r, s]), P),
             random_member(A, [up, down]),
             length(N, NCells), maplist([V]>>random_member(V, [p, q, r, s]), N),
             catch(add_transition(M, P, A, N, _), error(lead1_contradiction(_, _, _, _), _),
                   true) )).

%   what an index says about instances 1..Count, independent of its capacity and of the
%   order labels were given codes in
index_view(Ix, view(Count, NCells, NAttrs, Attrs, Nexts, Cls, PMs, IMs)) :-
    ix_count(Ix, Count), ix_ncells(Ix, NCells), ix_nattrs(Ix, NAttrs),
    forall(between(1, NCells, C), target_arrays(Ix, C, _, _)),
    ix_attrs(Ix, Attrs), ix_nexts(Ix, Nexts),
    ix_classes(Ix, Cls0), slots(Cls0, Count, Cls),
    ix_pred_masks(Ix, PMs0), slots(PMs0, Count, PMs),
    ix_instances(Ix, IMs0),
    findall(A-P, ( between(1, Count, I), arg(I, IMs0, im(A, _, P)) ), IMs).

slots(Arrs, Count, L) :-
    findall(Xs,
            ( arg(_, Arrs, Arr),
              findall(X, ( between(1, Count, I), arg(I, Arr, X) ), Xs) ),
            L).

test(extended_index_equals_fresh, [cleanup((clear_experience(t_ix), clear_model(t_ix)))]) :-
    random_store(t_ix, 3, 5, 150),
    experience_triples(t_ix, Ts),
    length(First, 20), append(First, Rest, Ts),
    clear_experience(t_ix), clear_model(t_ix),
    add_transitions(t_ix, First, _),
    model_index(t_ix, Ix0),                 % built from 20 instances (capacity 64)
    target_arrays(Ix0, 2, _, _),            % target 2 made now and extended, the others
                                            % made from the extended index (lazily)
    foldl([[P, A, N], _, _]>>( add_transition(t_ix, P, A, N, _), model_index(t_ix, _) ),
          Rest, _, _),                      % extended one by one, past its capacity
    model_index(t_ix, Extended),
    index_view(Extended, V1),
    nb_delete(lead1_tree_ix_t_ix),
    model_index(t_ix, Fresh),
    index_view(Fresh, V2),
    V1 == V2,
    forall(between(1, 5, Cell),
           ( cell_not_equal(Extended, Cell, NE1),
             cell_not_equal(Fresh, Cell, NE2),
             assertion(NE1 == NE2) )).

test(forget_index_drops_the_stored_index,
     [cleanup((clear_experience(t_fx), clear_model(t_fx)))]) :-
    random_store(t_fx, 5, 4, 30),
    model_index(t_fx, Ix), index_view(Ix, V1),
    forget_index(t_fx),
    \+ nb_current(lead1_tree_ix_t_fx, _),
    model_index(t_fx, Ix2), index_view(Ix2, V2),
    V1 == V2.

%   a model made anew (lead1_api:new_model/8, what WorldModel.clear() calls) keeps no
%   index of its old experience on the global stack
test(new_model_forgets_the_index,
     [cleanup((clear_experience(t_nm), clear_model(t_nm)))]) :-
    random_store(t_nm, 6, 4, 30),
    model_index(t_nm, _),
    assertion(nb_current(lead1_tree_ix_t_nm, _)),
    lead1_api:new_model(t_nm, 2, 2, [up, down], [p, q, r, s], [], @(false), _{}),
    \+ nb_current(lead1_tree_ix_t_nm, _).

%   a target's class bits and arrays made in one pass (target_data/5, what a learn
%   uses) are those target_nexts/3 and target_arrays/4 make apart: with few labels, and
%   with more than 15 (target_data/5 then makes them apart)
test(target_data_as_apart,
     [forall(member(Labels, [[p, q, r, s], many])),
      cleanup((clear_experience(t_td), clear_model(t_td)))]) :-
    clear_experience(t_td), clear_model(t_td),
    set_random(seed(7)),
    (   Labels == many -> numlist(1, 20, Ns), maplist([I, L]>>atom_concat(l, I, L), Ns, Ls)
    ;   Ls = Labels
    ),
    forall(between(1, 80, _),
           ( length(P, 4), maplist(random_pick(Ls), P),
             length(N, 4), maplist(random_pick(Ls), N),
             catch(add_transition(t_td, P, step, N, _),
                   error(lead1_contradiction(_, _, _, _), _), true) )),
    model_index(t_td, Ix),
    forall(between(1, 4, Cell),
           ( duplicate_term(Ix, IxA), duplicate_term(Ix, IxB),
             target_data(IxA, Cell, NB1, CL1, PM1),
             target_nexts(IxB, Cell, NB2),
             target_arrays(IxB, Cell, CL2, PM2),
             assertion(NB1-CL1-PM1 == NB2-CL2-PM2),
             assertion(IxA == IxB) )).

%   record fields are read with arg/3 in the compiled search (record_arg)
test(accessors_compiled_to_arg) :-
    clause(tree_node:own_predictive(_, Ctx, Cell), Body),
    Body = (arg(I, C, X), _),
    I == 1, C == Ctx, X == Cell.

%   a record made from a literal field list is the term itself (record_arg), the one
%   library(record)'s make_<c>/2 makes: listed fields set, the others their defaults
test(make_compiled_to_the_term) :-
    \+ ( clause(tree_node:cell_ctx(_, _, _, _, _, _, _, _), Body),
         sub_term(G, Body), compound(G), functor(G, make_ctx, 2) ),
    Fields = [cell(3), nattrs(8), mode(paper), max_depth(2)],
    current_record(ctx, tree_node:Def),
    record_arg:made_record(Def, Fields, T1),
    call(tree_node:make_ctx, Fields, T2),
    assertion(T1 =@= T2),
    assertion(\+ record_arg:made_record(v(a:integer), [a(1)], _)).

:- end_tests(tree_index).
