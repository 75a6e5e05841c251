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

%   the attributes a node at remaining depth 1 prunes (tree_node:conflict_pruned/3: those
%   on which two instances of different classes with no common predictive cell agree)
%   are those a comparison of their percepts cell by cell gives, with percepts packed
%   (few labels), not packed (more than 15) and both (a store that passed 15 labels
%   after its first instances): the unpacked ones are compared by their Label-Bits
%   lists, where a walk of every cell of each pair had taken an update of
%   ObstructedMaze's 970 cells past 15 minutes
test(conflict_pruned_as_cell_by_cell,
     [forall(member(Kind, [few, many, mixed])),
      cleanup((clear_experience(t_cp), clear_model(t_cp)))]) :-
    clear_experience(t_cp), clear_model(t_cp),
    set_random(seed(11)),
    numlist(1, 20, Ns), maplist([I, L]>>atom_concat(l, I, L), Ns, Many),
    length(Few, 4), append(Few, _, Many),
    NCells = 40,
    forall(between(1, 90, K),
           ( (   Kind == few -> Ls = Few
             ;   Kind == many -> Ls = Many
             ;   K =< 40 -> Ls = Few
             ;   Ls = Many
             ),
             length(P, NCells), maplist(random_pick(Ls), P),
             length(N, NCells), maplist(random_pick(Few), N),
             random_member(A, [up, down]),
             catch(add_transition(t_cp, P, A, N, _),
                   error(lead1_contradiction(_, _, _, _), _), true) )),
    model_index(t_cp, Ix),
    ix_count(Ix, Count),
    tree_search:new_counter(St),
    forall(member(Cell, [1, 17, 40]),
           ( tree_node:cell_ctx(Ix, none, Cell, 0, St, abstain, 3, Ctx),
             forall(between(1, 25, _),
                    ( random_between(2, 14, Len),
                      findall(I, ( between(1, Len, _), random_between(1, Count, I) ), Is0),
                      sort(Is0, Reps),
                      tree_node:conflict_pruned(Reps, Ctx, Pruned),
                      cell_by_cell_pruned(Reps, Ctx, NCells, Ref),
                      assertion(Pruned =:= Ref) )) )).

cell_by_cell_pruned(Reps, Ctx, NCells, Pruned) :-
    ctx_pred_masks(Ctx, PM),
    ctx_instances(Ctx, IMs),
    ctx_nattrs(Ctx, NA),
    findall(Bit,
            ( append(_, [X|Ys], Reps), member(Y, Ys),
              arg(X, PM, MX), arg(Y, PM, MY), MX /\ MY =:= 0,
              arg(X, IMs, im(AX, _, PX)), arg(Y, IMs, im(AY, _, PY)),
              (   between(1, NCells, J), arg(J, PX, V), arg(J, PY, W), V == W,
                  Bit is 1 << (4 * J)
              ;   AX == AY, AX \== none, Bit is 1 << (4 * NA)
              ) ),
            Bits),
    foldl([B, P0, P1]>>(P1 is P0 \/ B), Bits, 0, Pruned).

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
