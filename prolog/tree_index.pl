/*  LEAD1 world-model learner: the bitset index of a model's instances.
*/
:- module(tree_index,
          [ model_index/2,              % +Model, -Ix
            rows_index/2,               % +Rows, -Ix
            cell_not_equal/3,           % +Ix, +Cell, -NotE
            numlist_or_empty/2,         % +N, -List
            ix_gen/2, ix_count/2, ix_ncells/2, ix_nattrs/2, ix_attrs/2, ix_nexts/2,
            ix_classes/2, ix_pred_masks/2, ix_instances/2, ix_codes/2, ix_ones/2,
            ix_not_equal/2
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(yall)).
:- use_module(library(error)).
:- use_module(library(record)).
:- use_module(experience).
:- use_module(record_arg).
:- set_prolog_flag(optimise, true).   % arithmetic compiled inline (this file only)

/** <module> The learner's index: instance subsets as bitsets

The search (tree_search) works on sets of instances as unbounded integers, bit I =
instance I (bit 0 is never used). The index holds, for every attribute and value, the set
of instances taking it, for every target cell and class the set of instances in that
class, and per instance what the search reads one instance at a time. It is built from
the experience store once and extended in place (nb_setarg/3) as instances arrive, so an
update costs the new instance's work only. One index per model, in a global variable
(nb_setval/2 under `lead1_tree_ix_<Model>`): it is one large term mutated in place, which
no database store allows; it is rebuilt whenever the experience store's generation
changes (the store was cleared) or the percept width differs.

See docs/reconstruction.md#the-learner for the search the index serves.
*/

%   ix(Gen, Count, NCells, NAttrs, Attrs, Nexts, Classes, PredMasks, Instances, Codes,
%      Ones, NotEqual)
%     gen        the experience store's generation the index was built from
%     count      the instances indexed (1..Count)
%     ncells     the percept's cells; nattrs the attributes (cells, then the action)
%     attrs      a(VB1, ..., VBm): VBj the sorted list of Value-Bits of attribute j
%                (cells 1..n, the action n+1)
%     nexts      a(NB1, ..., NBt): NBc the sorted list of Class-Bits of target cell c
%     classes    a(CL1, ..., CLt): CLc = i(K1, ..., KCap), Ki the class of instance i at c
%     pred_masks a(PM1, ..., PMt): PMc = i(M1, ..., MCap), Mi the bitmask of the cells j
%                whose value in instance i equals its class at c (the candidates for a
%                predictive attribute); unused slots hold 0
%     instances  i(IM1, ..., IMCap): IMi = im(Action, Packed, Percept), Packed the
%                percept as one integer, 4 bits a cell (cell j at bits 4j..4j+3) holding
%                its label's code, or `none` once a model has more than 15 labels
%     codes      codes(Label-Code pairs), codes 1, 2, ... in order of appearance
%     ones       the integer with bit 4j set for every cell j (the "nibble" positions)
%     not_equal  a(X1, ..., Xt): Xc = 0 or ne(Count, NotE), the NotE of target cell c
%                (see cell_not_equal/3) for instances 1..Count, brought up to date when
%                used
%   Fields are read with ix_<field>/2, compiled to arg/3 (record_arg).
:- record ix(gen, count, ncells, nattrs, attrs, nexts, classes, pred_masks, instances,
             codes, ones, not_equal).

goal_expansion(G, E) :- record_arg_expansion(G, E).

%!  model_index(+Model:atom, -Ix) is det.
%
%   The index of every stored instance of Model: the stored one extended with the
%   instances added since, or a new one.
model_index(Model, Ix) :-
    experience_state(Model, Gen, Count),
    atom_concat(lead1_tree_ix_, Model, Key),
    (   nb_current(Key, Ix0),
        ix_gen(Ix0, Gen),
        ix_count(Ix0, C0),
        C0 =< Count,
        ix_ncells(Ix0, NC0),
        experience_width(Model, NC0)
    ->  (   C0 < Count
        ->  C1 is C0 + 1,
            forall(between(C1, Count, Id),
                   ( experience_instance(Model, Id, P, A, N),
                     nb_getval(Key, IxG),
                     index_add(IxG, Id, P, A, N) ))
        ;   true
        ),
        nb_getval(Key, Ix)
    ;   findall(Id-t(P, A, N), experience_instance(Model, Id, P, A, N), Insts),
        experience_width(Model, NCells),
        NAttrs is NCells + 1,
        build_index(Insts, Gen, Count, NCells, NAttrs, NCells, Ix0),
        nb_setval(Key, Ix0),
        nb_getval(Key, Ix)
    ).

%!  rows_index(+Rows:list, -Ix) is det.
%
%   A plain sample set (`Values-Class` rows, see tree:rows_tree/3) as an index with one
%   target "cell" (the class) and no action attribute.
rows_index(Rows, Ix) :-
    must_be(list, Rows),
    Rows = [Vs0-_|_],
    length(Vs0, NCells),
    findall(Id-t(P, none, n(C)),
            ( nth1(Id, Rows, Vs-C), P =.. [p|Vs] ),
            Insts),
    length(Insts, Count),
    build_index(Insts, 0, Count, NCells, NCells, 1, Ix).

build_index(Insts, Gen, Count, NCells, NAttrs, NTargets, Ix) :-
    numlist_or_empty(NAttrs, Js),
    maplist(attr_bits(Insts, NCells), Js, VBs),
    Attrs =.. [a|VBs],
    numlist_or_empty(NTargets, Cs),
    maplist(next_bits(Insts), Cs, NBs),
    Nexts =.. [a|NBs],
    Cap is max(64, 2*Count),
    maplist(instance_masks(NCells), Insts, Xs),
    maplist(class_array(Xs, Cap), Cs, CLs),
    Cls =.. [a|CLs],
    maplist(pm_array(Xs, Cap), Cs, PMl),
    PMs =.. [a|PMl],
    findall(L, ( between(1, NCells, J), arg(J, Attrs, VB), member(L-_, VB) ), Ls0),
    sort(Ls0, Ls),
    foldl([L, C0-[L-C0|T], C1-T]>>(C1 is C0 + 1), Ls, 1-Codes0, _-[]),
    Codes = codes(Codes0),
    pack_cells(Codes, NCells, PackJs),
    maplist(instance_im(PackJs, Codes), Insts, IMl),
    padded_array(IMl, Cap, IMs),
    nibble_ones(NCells, Ones),
    length(NEl, NTargets), maplist(=(0), NEl),
    NEs =.. [a|NEl],
    make_ix([gen(Gen), count(Count), ncells(NCells), nattrs(NAttrs), attrs(Attrs),
             nexts(Nexts), classes(Cls), pred_masks(PMs), instances(IMs), codes(Codes),
             ones(Ones), not_equal(NEs)], Ix).

%!  numlist_or_empty(+N, -List) is det.
%
%   1..N, or [] for N < 1.
numlist_or_empty(N, L) :-
    (   N >= 1 -> numlist(1, N, L) ; L = [] ).

instance_im(PackJs, codes(Codes), _-t(P, A, _), im(A, Packed, P)) :-
    packed_with(PackJs, Codes, P, Packed).

packed(Codes, NCells, P, Packed) :-
    pack_cells(codes(Codes), NCells, PackJs),
    packed_with(PackJs, Codes, P, Packed).

%   pack_cells(+Codes, +NCells, -PackJs): the cells to pack, or `none` once a model has
%   more than 15 labels
pack_cells(codes(Codes), NCells, PackJs) :-
    (   last(Codes, _-Max), Max > 15
    ->  PackJs = none
    ;   numlist_or_empty(NCells, PackJs)
    ).

packed_with(none, _, _, none).
packed_with(Js, Codes, P, Packed) :-
    Js \== none,
    foldl(pack_cell(Codes, P), Js, 0, Packed).

pack_cell(Codes, P, J, X0, X) :-
    arg(J, P, L),
    memberchk(L-C, Codes),
    X is X0 \/ (C << (4 * J)).

nibble_ones(NCells, Ones) :-
    numlist_or_empty(NCells, Js),
    foldl([J, O0, O]>>(O is O0 \/ (1 << (4 * J))), Js, 0, Ones).

class_array(Xs, Cap, C, Arr) :-
    maplist(x_class(C), Xs, Ks),
    padded_array(Ks, Cap, Arr).

x_class(C, x(N, _), K) :- arg(C, N, K).

pm_array(Xs, Cap, C, Arr) :-
    maplist(x_mask(C), Xs, Ms),
    padded_array(Ms, Cap, Arr).

x_mask(C, x(N, Masks), M) :-
    arg(C, N, K),
    mask_of(K, Masks, M).

mask_of(K, Masks, M) :-
    (   memberchk(K-M0, Masks) -> M = M0 ; M = 0 ).

%   i(E1, ..., En, 0, ...): slot I is instance I (bit I; bit 0 is never used)
padded_array(Es, Cap, Arr) :-
    length(Es, Len),
    Pad is Cap - Len,
    length(Zs, Pad), maplist(=(0), Zs),
    append(Es, Zs, Slots),
    Arr =.. [i|Slots].

attr_bits(Insts, NCells, J, VB) :-
    (   J =< NCells
    ->  maplist(cell_pair(J), Insts, Pairs)
    ;   maplist(action_pair, Insts, Pairs)
    ),
    pairs_bits(Pairs, VB).

cell_pair(J, Id-t(P, _, _), V-Id) :- arg(J, P, V).
action_pair(Id-t(_, V, _), V-Id).

next_bits(Insts, C, NB) :-
    maplist(next_pair(C), Insts, Pairs),
    pairs_bits(Pairs, NB).

next_pair(C, Id-t(_, _, N), V-Id) :- arg(C, N, V).

pairs_bits(Pairs, VB) :-
    keysort(Pairs, Sorted),
    group_pairs_by_key(Sorted, Groups),
    maplist([V-Ids, V-Bits]>>ids_bits(Ids, Bits), Groups, VB).

%   OR of 1<<I for I in Ids, in a balanced reduction (no quadratic bigint copying)
ids_bits(Ids, Bits) :-
    maplist([I, B]>>(B is 1 << I), Ids, Bs),
    or_reduce(Bs, Bits).

or_reduce([], 0).
or_reduce([B], B) :- !.
or_reduce(Bs, Bits) :-
    or_pairs(Bs, Bs1),
    or_reduce(Bs1, Bits).

or_pairs([], []).
or_pairs([B], [B]) :- !.
or_pairs([A, B|T], [C|R]) :- C is A \/ B, or_pairs(T, R).

instance_masks(NCells, _-t(P, _, N), x(N, Masks)) :-
    percept_masks(P, NCells, Masks).

%   percept_masks(+P, +NCells, -Masks): Label-Bits for every label of P, Bits its cells
%   (in order of first appearance: only looked up)
percept_masks(P, NCells, Masks) :-
    cell_masks(1, NCells, P, [], Masks).

cell_masks(J, N, P, M0, M) :-
    (   J > N
    ->  M = M0
    ;   arg(J, P, V),
        Bit is 1 << J,
        add_mask(M0, V, Bit, M1),
        J1 is J + 1,
        cell_masks(J1, N, P, M1, M)
    ).

add_mask([], V, Bit, [V-Bit]).
add_mask([W-B|T], V, Bit, L) :-
    (   W == V
    ->  B1 is B \/ Bit, L = [W-B1|T]
    ;   L = [W-B|L1],
        add_mask(T, V, Bit, L1)
    ).

index_add(Ix, Id, P, A, N) :-
    ix_ncells(Ix, NCells),
    ix_nattrs(Ix, NAttrs),
    ix_attrs(Ix, Attrs),
    ix_nexts(Ix, Nexts),
    ix_classes(Ix, Cls0),
    ix_codes(Ix, Codes0),
    add_codes(P, NCells, Codes0, Codes),
    (   Codes == Codes0 -> true ; nb_set_codes_of_ix(Codes, Ix) ),
    Bit is 1 << Id,
    forall(between(1, NCells, J),
           ( arg(J, P, V), arg(J, Attrs, VB0), vb_add(VB0, V, Bit, VB),
             nb_setarg(J, Attrs, VB) )),
    arg(NAttrs, Attrs, AB0), vb_add(AB0, A, Bit, AB), nb_setarg(NAttrs, Attrs, AB),
    functor(Nexts, _, NT),
    forall(between(1, NT, C),
           ( arg(C, N, K), arg(C, Nexts, NB0), vb_add(NB0, K, Bit, NB),
             nb_setarg(C, Nexts, NB) )),
    arg(1, Cls0, CL0),
    functor(CL0, _, Cap),
    (   Id > Cap
    ->  Cap2 is 2 * Cap,
        grow_arrays(Cls0, NT, Cap2),
        ix_pred_masks(Ix, PMs0),
        grow_arrays(PMs0, NT, Cap2),
        ix_instances(Ix, IMs0),
        IMs0 =.. [i|OldIMs],
        padded_array(OldIMs, Cap2, IMs1),
        nb_set_instances_of_ix(IMs1, Ix)
    ;   true
    ),
    ix_classes(Ix, Cls),
    ix_pred_masks(Ix, PMs),
    percept_masks(P, NCells, Masks),
    ix_instances(Ix, IMs),
    ix_codes(Ix, codes(CodeList)),
    packed(CodeList, NCells, P, Packed),
    nb_setarg(Id, IMs, im(A, Packed, P)),
    forall(between(1, NT, C),
           ( arg(C, N, K), mask_of(K, Masks, M),
             arg(C, Cls, CL), nb_setarg(Id, CL, K),
             arg(C, PMs, PM), nb_setarg(Id, PM, M) )),
    nb_set_count_of_ix(Id, Ix).

add_codes(P, NCells, codes(C0), Codes) :-
    numlist_or_empty(NCells, Js),
    foldl(add_code(P), Js, C0, C1),
    Codes = codes(C1).

add_code(P, J, C0, C) :-
    arg(J, P, L),
    (   memberchk(L-_, C0)
    ->  C = C0
    ;   length(C0, N), N1 is N + 1,
        append(C0, [L-N1], C)
    ).

%   every per-instance array of Arrs (one per target cell) padded to Cap slots
grow_arrays(Arrs, NT, Cap) :-
    forall(between(1, NT, C),
           ( arg(C, Arrs, Arr0),
             Arr0 =.. [i|Old],
             padded_array(Old, Cap, Arr),
             nb_setarg(C, Arrs, Arr) )).

vb_add([], V, Bit, [V-Bit]).
vb_add([W-B|T], V, Bit, L) :-
    compare(O, V, W),
    (   O == (=) -> B1 is B \/ Bit, L = [W-B1|T]
    ;   O == (<) -> L = [V-Bit, W-B|T]
    ;   L = [W-B|L1], vb_add(T, V, Bit, L1)
    ).

%!  cell_not_equal(+Ix, +Cell:integer, -NotE) is det.
%
%   NotE = e(NE1, ..., NEn), NEj the complement of the instances whose cell j equals
%   their class at target Cell (a predictive cell j of a subset S has S /\ NEj =:= 0).
%   Kept in the index per target cell and brought up to date with the instances added
%   since it was last used.
cell_not_equal(Ix, Cell, NotE) :-
    ix_count(Ix, Count),
    ix_ncells(Ix, NCells),
    ix_not_equal(Ix, NEs),
    arg(Cell, NEs, NE0),
    (   NE0 = ne(Count, NotE)
    ->  true
    ;   NE0 = ne(C0, NotE0)
    ->  C1 is C0 + 1,
        ix_pred_masks(Ix, PMs),
        arg(Cell, PMs, PM),
        NotE0 =.. [e|NEl0],
        new_predictive(C1, Count, NCells, PM, Clear),
        maplist(clear_bits, NEl0, Clear, NEl),
        NotE =.. [e|NEl],
        nb_setarg(Cell, NEs, ne(Count, NotE))
    ;   ix_attrs(Ix, Attrs),
        ix_nexts(Ix, Nexts),
        arg(Cell, Nexts, Classes),
        not_predictive(NCells, Attrs, Classes, NotE),
        nb_setarg(Cell, NEs, ne(Count, NotE))
    ).

%   new_predictive(+I, +Count, +NCells, +PM, -Clear): Clear lists, for every cell j, the
%   bits of the instances I..Count whose cell j equals their class (PM's masks)
new_predictive(I, Count, NCells, PM, Clear) :-
    length(Z, NCells), maplist(=(0), Z),
    Clear0 =.. [c|Z],
    forall(between(I, Count, K),
           ( arg(K, PM, M), KBit is 1 << K,
             forall(mask_member(M, J),
                    ( arg(J, Clear0, C0), C1 is C0 \/ KBit, nb_setarg(J, Clear0, C1) )) )),
    Clear0 =.. [c|Clear].

mask_member(M, J) :-
    M =\= 0,
    J0 is lsb(M),
    (   J = J0
    ;   M1 is M xor (1 << J0),
        mask_member(M1, J)
    ).

clear_bits(NE0, C, NE) :- NE is NE0 /\ \ C.

not_predictive(NCells, Attrs, Classes, NotE) :-
    numlist_or_empty(NCells, Js),
    maplist(ne_bits(Attrs, Classes), Js, NEs),
    NotE =.. [e|NEs].

ne_bits(Attrs, Classes, J, NE) :-
    arg(J, Attrs, VB),
    foldl(pred_bits(Classes), VB, 0, E),
    NE is \ E.

pred_bits(Classes, V-B, E0, E) :-
    (   memberchk(V-C, Classes) -> E is E0 \/ (B /\ C) ; E = E0 ).
