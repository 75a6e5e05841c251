/*  LEAD1 world-model learner: the bitset index of a model's instances.
*/
:- module(tree_index,
          [ model_index/2,              % +Model, -Ix
            forget_index/1,             % +Model
            rows_index/2,               % +Rows, -Ix
            cell_not_equal/3,           % +Ix, +Cell, -NotE
            target_arrays/4,            % +Ix, +Cell, -ClassOf, -PredMasks
            target_nexts/3,             % +Ix, +Cell, -ClassBits
            target_data/5,              % +Ix, +Cell, -ClassBits, -ClassOf, -PredMasks
            class_positions/5,          % +Ix, +Cell, +ClassBits, -Pos, -Bit
            numlist_or_empty/2,         % +N, -List
            nibble_steps/2,             % +NCells, -Steps
            nibbles_bits/3,             % +Steps, +NibbleMask, -Bits
            ix_gen/2, ix_count/2, ix_ncells/2, ix_nattrs/2, ix_attrs/2, ix_nexts/2,
            ix_classes/2, ix_pred_masks/2, ix_instances/2, ix_codes/2, ix_ones/2,
            ix_not_equal/2, ix_neighbours/2, nb_set_neighbours_of_ix/2, ix_masks/2
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(yall)).
:- use_module(library(error)).
:- use_module(library(record)).
:- use_module(library(assoc)).
:- use_module('../experience').
:- use_module('../record_arg').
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
%      Ones, NotEqual, Masks, NextPercepts, Neighbours)
%     gen        the experience store's generation the index was built from
%     count      the instances indexed (1..Count)
%     ncells     the percept's cells; nattrs the attributes (cells, then the action)
%     attrs      a(VB1, ..., VBm): VBj the sorted list of Value-Bits of attribute j
%                (cells 1..n, the action n+1)
%     nexts      a(NB1, ..., NBt): NBc the sorted list of Class-Bits of target cell c,
%                `none` until a search of target c needs it (target_nexts/3)
%     classes    a(CL1, ..., CLt): CLc = i(K1, ..., KCap), Ki the class of instance i at c
%     pred_masks a(PM1, ..., PMt): PMc = i(M1, ..., MCap), Mi the bitmask of the cells j
%                whose value in instance i equals its class at c (the candidates for a
%                predictive attribute); unused slots hold 0. CLc and PMc are `none`
%                until a search of target c needs them (target_arrays/4): they take
%                Count words and bigints per target cell, most of the index's memory
%                in a large view, and search `relative` searches only a few cells
%     instances  i(IM1, ..., IMCap): IMi = im(Action, Packed, Percept), Packed the
%                percept as one integer, 4 bits a cell (cell j at bits 4j..4j+3) holding
%                its label's code, or `none` once a model has more than 15 labels
%     codes      codes(Label-Code pairs), codes 1, 2, ... in order of appearance, or
%                `many` once the percepts show more than 15 labels (no percept is
%                packed from then on, so the codes are not needed; a list of all the
%                labels would cost a scan per new instance)
%     ones       the integer with bit 4j set for every cell j (the "nibble" positions)
%     not_equal  a(X1, ..., Xt): Xc = 0 or ne(Count, NotE), the NotE of target cell c
%                (see cell_not_equal/3) for instances 1..Count, brought up to date when
%                used
%     masks      i(X1, ..., XCap): Xi the Label-Bits list of instance i's percept (bit
%                j for cell j), what the pred_masks of a target are made from
%     next_percepts  i(N1, ..., NCap): Ni instance i's next percept, what the nexts of
%                a target are made from
%     neighbours `none`, or nb(Count, Groups): the groups of instances 1..Count that
%                differ at one attribute (tree_bound:neighbour_groups/2), made on first
%                use and made again once instances were added
%     class_pos  a(X1, ..., Xt): Xc = none or cp(Count, Keys, Pos, Bit), for instances
%                1..Count the position of their class at target c among its classes
%                Keys (in order) and that position's bit (see class_positions/5),
%                brought up to date when used
%   Fields are read with ix_<field>/2, compiled to arg/3 (record_arg).
:- record ix(gen, count, ncells, nattrs, attrs, nexts, classes, pred_masks, instances,
             codes, ones, not_equal, masks, next_percepts, neighbours=none, class_pos).

goal_expansion(G, E) :- record_arg_expansion(G, E).

%!  model_index(+Model:atom, -Ix) is det.
%
%   The index of every stored instance of Model: the stored one extended with the
%   instances added since, or a new one.
model_index(Model, Ix) :-
    experience_state(Model, Gen, Count),
    index_key(Model, Key),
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

%!  forget_index(+Model:atom) is det.
%
%   Drop Model's index (when its experience is cleared). The index of a store whose
%   generation changed is rebuilt on next use anyway, but until then it stays on the
%   global stack, and while the next one is built both are live: a second network
%   learned in the same process took the first one's index besides its own.
forget_index(Model) :-
    index_key(Model, Key),
    (   nb_current(Key, _) -> nb_delete(Key) ; true ).

%   index_key(+Model, -Key): the global variable holding Model's index
index_key(Model, Key) :-
    atom_concat(lead1_tree_ix_, Model, Key).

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
    findall(L, ( member(_-t(P, _, _), Insts), P =.. [_|Vs], sort(Vs, Ss), member(L, Ss) ),
            Ls0),
    sort(Ls0, Ls),
    (   longer_than(Ls, 15)
    ->  Codes0 = [], Codes = many
    ;   foldl([L, C0-[L-C0|T], C1-T]>>(C1 is C0 + 1), Ls, 1-Codes0, _-[]),
        Codes = codes(Codes0)
    ),
    digit_codes(Codes, DCodes),
    maplist(instance_im(DCodes, NCells), Insts, IMDs),
    pairs_keys_values(IMDs, IMl, Strs),
    numlist_or_empty(NCells, Js),
    (   Strs = [S1|_], S1 \== none
    ->  nibble_ones(Count, OnesI),
        AllI is (1 << (Count + 1)) - 2,
        maplist(grid_bits(Strs, NCells, Codes0, OnesI-AllI), Js, GVBs)
    ;   maplist(attr_bits(Insts, NCells), Js, GVBs)
    ),
    (   NAttrs > NCells
    ->  attr_bits(Insts, NCells, NAttrs, AVB), append(GVBs, [AVB], VBs)
    ;   VBs = GVBs
    ),
    Attrs =.. [a|VBs],
    Cap is max(64, 2*Count),
    length(CLs, NTargets), maplist(=(none), CLs),
    Nexts =.. [a|CLs],                  % made per target on use (target_nexts/3)
    findall(N, member(_-t(_, _, N), Insts), NPl),
    padded_array(NPl, Cap, NPs),
    Cls =.. [a|CLs],                    % made per target on use (target_arrays/4)
    PMs =.. [a|CLs],
    padded_array(IMl, Cap, IMs),
    nibble_ones(NCells, Ones),
    nibble_steps(NCells, Steps),
    maplist(im_masks(Codes0, m(NCells, Ones, Steps, sorted)), IMl, Ml),
    padded_array(Ml, Cap, MAs),
    length(NEl, NTargets), maplist(=(0), NEl),
    NEs =.. [a|NEl],
    CPs =.. [a|CLs],                    % made per target on use (class_positions/5)
    make_ix([gen(Gen), count(Count), ncells(NCells), nattrs(NAttrs), attrs(Attrs),
             nexts(Nexts), classes(Cls), pred_masks(PMs), instances(IMs), codes(Codes),
             ones(Ones), not_equal(NEs), masks(MAs), next_percepts(NPs),
             class_pos(CPs)], Ix).

%!  numlist_or_empty(+N, -List) is det.
%
%   1..N, or [] for N < 1.
numlist_or_empty(N, L) :-
    (   N >= 1 -> numlist(1, N, L) ; L = [] ).

%   the instance's im/3 term and its percept's hexadecimal digits as a term d(...) (cell
%   NCells first), or `none` (more than 15 labels: Codes is `many`)
%   (Codes as digit_codes/2 gives them)
instance_im(Codes, NCells, _-t(P, A, _), im(A, Packed, P)-Str) :-
    (   Codes = codes(CodeList)
    ->  (   NCells =< 13                % the packed percept a small integer: summed
        ->  cell_digits(1, NCells, P, CodeList, [0'0], Ds, 0, Packed)
        ;   cell_digits(1, NCells, P, CodeList, [0'0], Ds),
            hex_number(Ds, Packed)      % (a bigint: read once, not made 4 bits a step)
        ),
        Str =.. [d|Ds]
    ;   Packed = none, Str = none
    ).

%   digit_codes(+Codes, -DCodes): codes(Label-Code pairs) as codes(Label-c(Code,
%   Digit)), the code's hexadecimal digit found once, not per cell; `many` stays
digit_codes(many, many).
digit_codes(codes(CL), codes(DL)) :-
    maplist([L-C, L-c(C, D)]>>hex_digit(C, D), CL, DL).

packed(Codes, NCells, P, Packed) :-
    digit_codes(Codes, DCodes),
    instance_im(DCodes, NCells, 0-t(P, 0, 0), im(_, Packed, _)-_).

%   the list has more than N elements (it is not walked further)
longer_than(L, N) :-
    length(Prefix, N),
    append(Prefix, [_|_], L),
    !.

%   grid_bits(+Strs, +NCells, +Codes, +OnesAll, +J, -VB): the Value-Bits of grid cell J
%   from the instances' digit strings (instance Count most significant)
grid_bits(Strs, NCells, Codes, OnesAll, J, VB) :-
    Pos is NCells - J + 1,
    str_digits(Strs, Pos, [0'0], Ds),
    hex_number(Ds, X),
    code_bits(Codes, X, OnesAll, VB).

str_digits([], _, Ds, Ds).
str_digits([S|Ss], Pos, Ds0, Ds) :-
    arg(Pos, S, D),
    str_digits(Ss, Pos, [D|Ds0], Ds).

%   code_bits(+Codes, +X, +Ones-All, -VB): Label-Bits for the Label-Code pairs whose code
%   X holds in some nibble of Ones (All: every position); the most frequent value's
%   bits are All less the others' (one nibble mask fewer to turn into a bitset)
code_bits(Codes, X, Ones-All, VB) :-
    findall(L-E, ( member(L-K, Codes), nibble_eq(X, K, Ones, E), E =\= 0 ), LEs),
    (   LEs = [L1-_]
    ->  VB = [L1-All]
    ;   foldl(most_bits, LEs, none, Most),
        maplist(le_bits(Most), LEs, VB0),
        foldl(or_bits, VB0, 0, Others),
        Rest is All /\ \ Others,
        maplist(most_fill(Most, Rest), VB0, VB)
    ).

most_bits(L-E, none, L-N) :- !, N is popcount(E).
most_bits(L-E, L0-N0, M) :-
    N is popcount(E),
    ( N > N0 -> M = L-N ; M = L0-N0 ).

le_bits(M-_, L-E, L-B) :-
    (   L == M -> B = most ; nibble_mask_bits(E, B) ).

or_bits(_-B, O0, O) :- ( B == most -> O = O0 ; O is O0 \/ B ).

most_fill(M-_, Rest, L-B0, L-B) :- ( L == M -> B = Rest ; B = B0 ).

%   the hexadecimal digits of the packed percept, cell NCells first (most significant),
%   and (cell_digits/8) the packed percept itself, cell J's code at bits 4J..4J+3,
%   summed as it goes where it stays a small integer (no number read back from the
%   digits)
cell_digits(J, N, P, Codes, Ds0, Ds) :-
    (   J > N
    ->  Ds = Ds0
    ;   arg(J, P, L),
        memberchk(L-c(_, D), Codes),
        J1 is J + 1,
        cell_digits(J1, N, P, Codes, [D|Ds0], Ds)
    ).

cell_digits(J, N, P, Codes, Ds0, Ds, X0, X) :-
    (   J > N
    ->  Ds = Ds0, X = X0
    ;   arg(J, P, L),
        memberchk(L-c(C, D), Codes),
        X1 is X0 \/ (C << (4 * J)),
        J1 is J + 1,
        cell_digits(J1, N, P, Codes, [D|Ds0], Ds, X1, X)
    ).

nibble_ones(NCells, Ones) :-
    (   NCells < 1 -> Ones = 0 ; Ones is (16^(NCells + 1) - 1) // 15 - 1 ).

%   Bitsets are built in C, not bit by bit: the values of N positions are written as
%   the hexadecimal digits of one integer (a code 1..15 per position), the positions
%   holding code K are the zero nibbles of its xor with K in every nibble, and that
%   nibble mask (each nibble 0 or 1) printed in hexadecimal is the bitset in binary.
%   (a table: the digit found by first-argument indexing, not computed per cell)
hex_digit(0, 0'0).
hex_digit(1, 0'1).
hex_digit(2, 0'2).
hex_digit(3, 0'3).
hex_digit(4, 0'4).
hex_digit(5, 0'5).
hex_digit(6, 0'6).
hex_digit(7, 0'7).
hex_digit(8, 0'8).
hex_digit(9, 0'9).
hex_digit(10, 0'a).
hex_digit(11, 0'b).
hex_digit(12, 0'c).
hex_digit(13, 0'd).
hex_digit(14, 0'e).
hex_digit(15, 0'f).

%   hex_number(+Digits, -N): N from its hexadecimal digits, most significant first.
%   number_codes/2 reads a long number a digit at a time, each step an operation on
%   the whole number so far: quadratic (an 80,000-digit bitset took 0.2 s, half of
%   klamt_tcr's learn at 80,000 instances). So a long list is read in chunks of
%   hex_chunk/1 digits, joined pairwise (n log n).
hex_number(Ds, N) :-
    hex_chunk(Max),
    (   longer_than(Ds, Max)
    ->  hex_chunks(Ds, Max, Chunks),
        join_chunks(Chunks, N-_)
    ;   number_codes(N, [0'0, 0'x|Ds])
    ).

hex_chunk(512).

%   hex_chunks(+Ds, +Max, -Chunks): Value-Digits pairs of the chunks, most significant
%   first
hex_chunks([], _, []) :- !.
hex_chunks(Ds, Max, [V-Len|Cs]) :-
    take_digits(Max, Ds, Chunk, Rest, 0, Len),
    number_codes(V, [0'0, 0'x|Chunk]),
    hex_chunks(Rest, Max, Cs).

take_digits(K, Ds, Chunk, Rest, L0, L) :-
    (   ( K =:= 0 ; Ds == [] )
    ->  Chunk = [], Rest = Ds, L = L0
    ;   Ds = [D|Ds1], Chunk = [D|Chunk1],
        K1 is K - 1, L1 is L0 + 1,
        take_digits(K1, Ds1, Chunk1, Rest, L1, L)
    ).

%   the chunks joined, the more significant of each pair shifted above the other
join_chunks([C], C) :- !.
join_chunks(Cs, C) :-
    join_pairs(Cs, Cs1),
    join_chunks(Cs1, C).

join_pairs([], []).
join_pairs([C], [C]) :- !.
join_pairs([Hi-HL, Lo-LL|T], [V-L|R]) :-
    V is (Hi << (4 * LL)) \/ Lo,
    L is HL + LL,
    join_pairs(T, R).

%   nibble_bits(+X, +K, +Ones, -Bits): bit j of Bits for every nibble j of Ones holding
%   K in X (nibble_eq/4: that nibble mask)
nibble_bits(X, K, Ones, Bits) :-
    nibble_eq(X, K, Ones, E),
    nibble_mask_bits(E, Bits).

nibble_eq(X, K, Ones, E) :-
    Z is X xor (K * Ones),
    T is Z \/ (Z >> 1) \/ (Z >> 2) \/ (Z >> 3),
    E is Ones /\ \ T.

nibble_mask_bits(E, Bits) :-
    (   E =:= 0
    ->  Bits = 0
    ;   N is msb(E) // 4,
        compress_steps(N, Steps),
        foldl(compress_step, Steps, E, Bits)
    ).

%!  nibble_steps(+NCells, -Steps) is det.
%
%   The compress steps for a nibble mask of cells 1..NCells (nibbles_bits/3): found once
%   for the many masks of one width (more steps than a mask needs change nothing: its
%   bits are already at the bottom).
nibble_steps(NCells, Steps) :-
    L0 is 4 * (max(1, NCells) + 1),     % the bits of nibbles 0..NCells, rounded up to a
    L is 1 << (msb(L0 - 1) + 1),        % power of two (compress_steps/2's masks are made
    steps_(1, L, Steps).                % for twice that: more words than these need)

%!  nibbles_bits(+Steps, +E, -Bits) is det.
%
%   nibble_mask_bits/2 with the Steps of nibble_steps/2: bit j of Bits for nibble j of E.
nibbles_bits([], X, X).
nibbles_bits([S-M|T], X0, X) :-
    X1 is (X0 \/ (X0 >> S)) /\ M,
    nibbles_bits(T, X1, X).

%   Compressing a nibble mask: log2(N) steps, each merging neighbouring fields of bits
%   into one of twice the width (Hacker's Delight's compress for a regular mask), the
%   last leaving bit j for nibble j. The steps' masks are kept per size class.
compress_step(S-M, X0, X) :-
    X is (X0 \/ (X0 >> S)) /\ M.

:- dynamic compress_steps_/2.

compress_steps(N, Steps) :-
    L0 is 4 * (N + 1),
    L is 1 << (msb(L0) + 1),            % sizes by powers of two: few kept
    (   compress_steps_(L, Steps)
    ->  true
    ;   steps_(1, L, Steps),
        assertz(compress_steps_(L, Steps))
    ).

steps_(W, L, Steps) :-
    (   4 * W >= L
    ->  Steps = []
    ;   S is 3 * W, F is 2 * W, P is 8 * W,
        NF is (L + P - 1) // P,
        M is ((1 << F) - 1) * (((1 << (P * NF)) - 1) // ((1 << P) - 1)),
        Steps = [S-M|T],
        W1 is 2 * W,
        steps_(W1, L, T)
    ).

%   the Label-Bits list of a packed percept (bit j: cell j holds Label), in label order;
%   m(NCells, Ones, Steps, Order): the cells, their nibble positions and compress steps
%   (nibble_steps/2), and whether Codes are in label order (`sorted`, as build_index/7
%   makes them: the masks come in that order) or not (codes added since: `unsorted`)
im_masks(Codes, m(NCells, Ones, Steps, Order), im(_, Packed, P), Masks) :-
    (   Packed == none
    ->  percept_masks(P, NCells, Masks)
    ;   Order == sorted
    ->  code_masks(Codes, Packed, Ones, Steps, Masks)
    ;   code_masks(Codes, Packed, Ones, Steps, Ms),
        keysort(Ms, Masks)
    ).

%   the L-B pairs of the codes the packed percept holds (nibble_bits/4's), in the order
%   of Codes
code_masks([], _, _, _, []).
code_masks([L-C|Cs], Packed, Ones, Steps, Ms) :-
    nibble_eq(Packed, C, Ones, E),
    (   E =:= 0
    ->  code_masks(Cs, Packed, Ones, Steps, Ms)
    ;   nibbles_bits(Steps, E, B),
        Ms = [L-B|Ms1],
        code_masks(Cs, Packed, Ones, Steps, Ms1)
    ).

%!  target_arrays(+Ix, +Cell, -ClassOf, -PredMasks) is det.
%
%   The classes and pred_masks arrays of target Cell (see ix/13), made on first use
%   from the target's Class-Bits and the instances' percept masks and kept in Ix.
target_arrays(Ix, Cell, CL, PM) :-
    ix_classes(Ix, Cls),
    arg(Cell, Cls, CL0),
    (   CL0 \== none
    ->  CL = CL0,
        ix_pred_masks(Ix, PMs), arg(Cell, PMs, PM)
    ;   ix_count(Ix, Count),
        ix_masks(Ix, MAs),
        functor(MAs, _, Cap),
        ix_next_percepts(Ix, NPs),
        Pad is Cap - Count,
        zeros(Pad, Zs),                 % the free slots, one list for both arrays
        target_rows(1, Count, Cell, NPs, MAs, Ks, Zs, Ms, Zs),
        CL1 =.. [i|Ks],
        PM1 =.. [i|Ms],
        nb_setarg(Cell, Cls, CL1),
        ix_pred_masks(Ix, PMs), nb_setarg(Cell, PMs, PM1),
        arg(Cell, Cls, CL), arg(Cell, PMs, PM)
    ).

%   target_rows(+I, +Count, +Cell, +NPs, +MAs, -Ks, +KT, -Ms, +MT): for instances
%   I..Count, the class at Cell (its next label) and the mask of the cells holding it,
%   the lists ending in KT and MT; one pass, the arrays then made at once (no
%   slot-by-slot setarg)
target_rows(I, Count, Cell, NPs, MAs, Ks, KT, Ms, MT) :-
    (   I > Count
    ->  Ks = KT, Ms = MT
    ;   arg(I, NPs, N), arg(Cell, N, K),
        arg(I, MAs, Masks), mask_of(K, Masks, M),
        Ks = [K|Ks1], Ms = [M|Ms1],
        I1 is I + 1,
        target_rows(I1, Count, Cell, NPs, MAs, Ks1, KT, Ms1, MT)
    ).

%   zeros(+N, -Zs): a list of N zeros
zeros(N, Zs) :-
    length(Zs, N),
    maplist(=(0), Zs).

%!  target_data(+Ix, +Cell, -Classes, -ClassOf, -PredMasks) is det.
%
%   target_nexts/3 and target_arrays/4 of Cell. Made together where neither is made
%   yet (a learn's every cell): one pass over the instances reads each one's class once
%   for the class bits, its class slot and its predictive mask.
target_data(Ix, Cell, Classes, CL, PM) :-
    ix_nexts(Ix, Nexts),
    arg(Cell, Nexts, NB0),
    ix_classes(Ix, Cls),
    arg(Cell, Cls, CL0),
    (   NB0 == none,
        CL0 == none,
        ix_count(Ix, Count),
        ix_next_percepts(Ix, NPs),
        ix_masks(Ix, MAs),
        functor(MAs, _, Cap),
        Pad is Cap - Count,
        zeros(Pad, Zs),
        target_digit_rows(1, Count, Cell, NPs, MAs, [], Map, 0, [0'0], Ds,
                          Ks, Zs, Ms, Zs)
    ->  digits_bits(Ds, Count, Map, NB),
        nb_setarg(Cell, Nexts, NB),
        CL1 =.. [i|Ks],
        PM1 =.. [i|Ms],
        nb_setarg(Cell, Cls, CL1),
        ix_pred_masks(Ix, PMs), nb_setarg(Cell, PMs, PM1),
        arg(Cell, Nexts, Classes),
        arg(Cell, Cls, CL), arg(Cell, PMs, PM)
    ;   target_nexts(Ix, Cell, Classes),
        target_arrays(Ix, Cell, CL, PM)
    ).

%   target_digit_rows(+I, +Count, +Cell, +NPs, +MAs, +Map0, -Map, +NV0, +Ds0, -Ds,
%   -Ks, +KT, -Ms, +MT): next_digits/9 and target_rows/9 in one pass; fails at a 16th
%   class (as next_digits/9)
target_digit_rows(I, Count, Cell, NPs, MAs, Map0, Map, NV0, Ds0, Ds, Ks, KT, Ms, MT) :-
    (   I > Count
    ->  Map = Map0, Ds = Ds0, Ks = KT, Ms = MT
    ;   arg(I, NPs, N),
        arg(Cell, N, K),
        value_digit(K, Map0, Map1, NV0, NV1, D),
        arg(I, MAs, Masks), mask_of(K, Masks, M),
        Ks = [K|Ks1], Ms = [M|Ms1],
        I1 is I + 1,
        target_digit_rows(I1, Count, Cell, NPs, MAs, Map1, Map, NV1, [D|Ds0], Ds,
                          Ks1, KT, Ms1, MT)
    ).

%!  target_nexts(+Ix, +Cell, -Classes) is det.
%
%   The sorted Class-Bits list of target Cell (see ix/14), made on first use from the
%   instances' next percepts and kept in Ix.
target_nexts(Ix, Cell, Classes) :-
    ix_nexts(Ix, Nexts),
    arg(Cell, Nexts, NB0),
    (   NB0 \== none
    ->  Classes = NB0
    ;   ix_count(Ix, Count),
        ix_next_percepts(Ix, NPs),
        next_bits(NPs, Count, Cell, NB),
        nb_setarg(Cell, Nexts, NB),
        arg(Cell, Nexts, Classes)
    ).

%   next_bits(+NPs, +Count, +Cell, -NB): value_bits/3 of cell Cell of the next percepts
%   of instances 1..Count, read from the array (no list of the instances made)
next_bits(NPs, Count, Cell, NB) :-
    (   next_digits(1, Count, NPs, Cell, [], Map, 0, [0'0], Ds)
    ->  digits_bits(Ds, Count, Map, NB)
    ;   findall(V-Id, ( between(1, Count, Id), arg(Id, NPs, N), arg(Cell, N, V) ), Pairs),
        pairs_bits(Pairs, NB)
    ).

%   value_digits/9 on instances I..Count's next labels at Cell
next_digits(I, Count, NPs, Cell, Map0, Map, NV0, Ds0, Ds) :-
    (   I > Count
    ->  Map = Map0, Ds = Ds0
    ;   arg(I, NPs, N),
        arg(Cell, N, V),
        value_digit(V, Map0, Map1, NV0, NV1, D),
        I1 is I + 1,
        next_digits(I1, Count, NPs, Cell, Map1, Map, NV1, [D|Ds0], Ds)
    ).

mask_of(K, Masks, M) :-
    (   memberchk(K-M0, Masks) -> M = M0 ; M = 0 ).

%   i(E1, ..., En, 0, ...): slot I is instance I (bit I; bit 0 is never used)
padded_array(Es, Cap, Arr) :-
    length(Es, Len),
    Pad is Cap - Len,
    zeros(Pad, Zs),
    append(Es, Zs, Slots),
    Arr =.. [i|Slots].

attr_bits(Insts, NCells, J, VB) :-
    (   J =< NCells -> Get = p(J) ; Get = a ),
    value_bits(Insts, Get, VB).

%   value_bits(+Insts, +Get, -VB): the Value-Bits list of one attribute (Get: p(J) cell
%   J of the percept, n(C) cell C of the next percept, `a` the action) over Insts
%   (Id-t(P, A, N), the Ids 1, 2, ... in order); through hex_number/2 and
%   nibble_bits/4 while it takes at most 15 values
value_bits(Insts, Get, VB) :-
    (   value_digits(Insts, Get, [], Map, 0, [0'0], Ds, 0, Count)
    ->  digits_bits(Ds, Count, Map, VB)
    ;   findall(V-Id, ( member(Id-T, Insts), get_value(Get, T, V) ), Pairs),
        pairs_bits(Pairs, VB)
    ).

%   digits_bits(+Ds, +Count, +Map, -VB): the Value-Bits list of the values whose
%   hexadecimal digits (instance Count first) are Ds, Map their V-c(K, Digit)
digits_bits(Ds, Count, Map, VB) :-
    hex_number(Ds, X),
    nibble_ones(Count, Ones),
    All is (1 << (Count + 1)) - 2,
    msort(Map, Sorted),
    maplist([V-c(K, _), V-K]>>true, Sorted, Codes),
    code_bits(Codes, X, Ones-All, VB).

%   value_digits(+Insts, +Get, +Map0, -Map, +NV, +Ds0, -Ds, +N0, -N): the values'
%   hexadecimal digits, Map their V-c(K, Digit) (K 1, 2, ... in order of appearance);
%   fails at a 16th value (so the map, scanned once per instance, stays short)
value_digits([], _, Map, Map, _, Ds, Ds, N, N).
value_digits([_-T|Ts], Get, Map0, Map, NV0, Ds0, Ds, N0, N) :-
    get_value(Get, T, V),
    value_digit(V, Map0, Map1, NV0, NV1, D),
    N1 is N0 + 1,
    value_digits(Ts, Get, Map1, Map, NV1, [D|Ds0], Ds, N1, N).

%   value_digit(+V, +Map0, -Map, +NV0, -NV, -D): V's hexadecimal digit D, from Map0 or
%   the next one (NV values so far); fails at a 16th value
value_digit(V, Map0, Map, NV0, NV, D) :-
    (   memberchk(V-c(_, D), Map0)
    ->  Map = Map0, NV = NV0
    ;   NV0 < 15,
        NV is NV0 + 1,
        hex_digit(NV, D),
        Map = [V-c(NV, D)|Map0]
    ).

get_value(p(J), t(P, _, _), V) :- arg(J, P, V).
get_value(n(C), t(_, _, N), V) :- arg(C, N, V).
get_value(a, t(_, A, _), A).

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

percept_masks(P, NCells, Masks) :-
    findall(V-J, ( between(1, NCells, J), arg(J, P, V) ), Pairs),
    pairs_bits(Pairs, Masks).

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
    cells_set(1, NCells, P, Attrs, Bit),
    vb_set(Attrs, NAttrs, A, Bit),
    functor(Nexts, _, NT),
    nexts_set(1, NT, N, Nexts, Bit),
    ix_masks(Ix, MAs0),
    functor(MAs0, _, Cap),
    (   Id > Cap
    ->  Cap2 is 2 * Cap,
        grow_arrays(Cls0, NT, Cap2),
        ix_pred_masks(Ix, PMs0),
        grow_arrays(PMs0, NT, Cap2),
        ix_instances(Ix, IMs0),
        IMs0 =.. [i|OldIMs],
        padded_array(OldIMs, Cap2, IMs1),
        nb_set_instances_of_ix(IMs1, Ix),
        MAs0 =.. [i|OldMAs],
        padded_array(OldMAs, Cap2, MAs1),
        nb_set_masks_of_ix(MAs1, Ix),
        ix_next_percepts(Ix, NPs0),
        NPs0 =.. [i|OldNPs],
        padded_array(OldNPs, Cap2, NPs1),
        nb_set_next_percepts_of_ix(NPs1, Ix)
    ;   true
    ),
    ix_classes(Ix, Cls),
    ix_pred_masks(Ix, PMs),
    ix_instances(Ix, IMs),
    ix_codes(Ix, Codes1),
    packed(Codes1, NCells, P, Packed),
    ix_ones(Ix, Ones),
    (   Codes1 = codes(CodeList) -> true ; CodeList = [] ),
    nibble_steps(NCells, Steps),
    im_masks(CodeList, m(NCells, Ones, Steps, unsorted), im(A, Packed, P), Masks),
    nb_setarg(Id, IMs, im(A, Packed, P)),
    ix_masks(Ix, MAs), nb_setarg(Id, MAs, Masks),
    ix_next_percepts(Ix, NPs), nb_setarg(Id, NPs, N),
    targets_set(1, NT, Id, N, Masks, Cls, PMs),
    nb_set_count_of_ix(Id, Ix).

%   The loops of index_add/5 over the cells and the target cells, one step a cell (a
%   forall/2 over between/3 makes a call of its goal term per cell, three times the
%   cells per added instance).

%   cells_set(+J, +NCells, +P, +Attrs, +Bit): Bit added to the bits of the value of
%   cells J..NCells of percept P (vb_set/4)
cells_set(J, NCells, P, Attrs, Bit) :-
    (   J > NCells
    ->  true
    ;   arg(J, P, V),
        vb_set(Attrs, J, V, Bit),
        J1 is J + 1,
        cells_set(J1, NCells, P, Attrs, Bit)
    ).

%   nexts_set(+C, +NT, +N, +Nexts, +Bit): Bit added to the class bits of the next
%   label at each target C..NT whose class bits are made (not `none`)
nexts_set(C, NT, N, Nexts, Bit) :-
    (   C > NT
    ->  true
    ;   arg(C, Nexts, NB0),
        (   NB0 == none
        ->  true
        ;   arg(C, N, K),
            vb_set(Nexts, C, K, Bit)
        ),
        C1 is C + 1,
        nexts_set(C1, NT, N, Nexts, Bit)
    ).

%   targets_set(+C, +NT, +Id, +N, +Masks, +Cls, +PMs): slot Id of the class and
%   predictive-mask arrays of each target C..NT that has them (not `none`)
targets_set(C, NT, Id, N, Masks, Cls, PMs) :-
    (   C > NT
    ->  true
    ;   arg(C, Cls, CL),
        (   CL == none
        ->  true
        ;   arg(C, N, K),
            mask_of(K, Masks, M),
            nb_setarg(Id, CL, K),
            arg(C, PMs, PM),
            nb_setarg(Id, PM, M)
        ),
        C1 is C + 1,
        targets_set(C1, NT, Id, N, Masks, Cls, PMs)
    ).

%   add_codes(+P, +NCells, +Codes0, -Codes): Codes0 with the labels of P it lacks
%   (codes 16 and more: `many`, which stays)
add_codes(_, _, many, Codes) => Codes = many.
add_codes(P, NCells, codes(C0), Codes) =>
    numlist_or_empty(NCells, Js),
    foldl(add_code(P), Js, C0, C1),
    (   longer_than(C1, 15) -> Codes = many ; Codes = codes(C1) ).

add_code(P, J, C0, C) :-
    arg(J, P, L),
    (   memberchk(L-_, C0)
    ->  C = C0
    ;   length(C0, N), N1 is N + 1,
        append(C0, [L-N1], C)
    ).

%   every per-instance array of Arrs (one per target cell) padded to Cap slots
grow_arrays(Arrs, NT, Cap) :-
    forall(( between(1, NT, C), arg(C, Arrs, Arr0), Arr0 \== none ),
           ( Arr0 =.. [i|Old],
             padded_array(Old, Cap, Arr),
             nb_setarg(C, Arrs, Arr) )).

%   vb_set(+Arr, +J, +V, +Bit): Bit added to the bits of value V in the Value-Bits list
%   at arg J of Arr, in place: a value already listed has its pair's bits replaced
%   (nb_setarg/3 copies that integer only, not the list and every value's bits), a new
%   one is inserted in order (vb_add/4: the list copied in)
vb_set(Arr, J, V, Bit) :-
    arg(J, Arr, VB0),
    (   value_pair(VB0, V, Pair)
    ->  arg(2, Pair, B0),
        B is B0 \/ Bit,
        nb_setarg(2, Pair, B)
    ;   vb_add(VB0, V, Bit, VB),
        nb_setarg(J, Arr, VB)
    ).

%   value_pair(+VB, +V, -Pair): the pair of V in the sorted Value-Bits list VB
value_pair([Pair|T], V, P) :-
    Pair = W-_,
    compare(O, V, W),
    (   O == (=) -> P = Pair
    ;   O == (>) -> value_pair(T, V, P)
    ).

vb_add([], V, Bit, [V-Bit]).
vb_add([W-B|T], V, Bit, L) :-
    compare(O, V, W),
    (   O == (=) -> B1 is B \/ Bit, L = [W-B1|T]
    ;   O == (<) -> L = [V-Bit, W-B|T]
    ;   L = [W-B|L1], vb_add(T, V, Bit, L1)
    ).

%!  class_positions(+Ix, +Cell:integer, +Classes:list, -Pos, -Bit) is det.
%
%   For every instance I of 1..Count, arg I of Pos is the position P of its class at
%   target Cell in Classes (the Class-Bits list of target_nexts/3, 1 for the first) and
%   arg I of Bit is 1 << (P - 1); Pos and Bit have the index's capacity of slots (0
%   past Count). Kept in the index per target cell (ix `class_pos`) and brought up to
%   date with the instances added since it was last used, a lookup each, so that a
%   search's context (tree_node:cell_ctx/8) does not walk every instance; made again
%   from the class sets when Classes has another class (the positions move) or the
%   capacity grew.
class_positions(Ix, Cell, Classes, Pos, Bit) :-
    ix_count(Ix, Count),
    ix_class_pos(Ix, CPs),
    arg(Cell, CPs, X0),
    pairs_keys(Classes, Keys),
    (   X0 = cp(C0, Keys0, Pos0, Bit0),
        Keys0 == Keys,
        functor(Pos0, _, Cap0),
        Count =< Cap0
    ->  (   C0 < Count
        ->  ix_classes(Ix, Cls),
            arg(Cell, Cls, CL),
            C1 is C0 + 1,
            add_positions(C1, Count, CL, Keys, Pos0, Bit0),
            nb_setarg(1, X0, Count)
        ;   true
        ),
        Pos = Pos0, Bit = Bit0
    ;   ix_masks(Ix, MAs),
        functor(MAs, _, Cap),
        functor(Pos1, i, Cap),
        functor(Bit1, i, Cap),
        class_slots(Classes, 1, Pos1, Bit1),
        C1 is Count + 1,
        zero_slots(C1, Cap, Pos1, Bit1),
        nb_setarg(Cell, CPs, cp(Count, Keys, Pos1, Bit1)),
        arg(Cell, CPs, cp(_, _, Pos, Bit))
    ).

%   add_positions(+I, +Count, +CL, +Keys, +Pos, +Bit): the slots of instances I..Count
%   set from their class (CL) and its position in Keys
add_positions(I, Count, CL, Keys, Pos, Bit) :-
    (   I > Count
    ->  true
    ;   arg(I, CL, K),
        nth1(P, Keys, K), !,
        B is 1 << (P - 1),
        nb_setarg(I, Pos, P),
        nb_setarg(I, Bit, B),
        I1 is I + 1,
        add_positions(I1, Count, CL, Keys, Pos, Bit)
    ).

%   class_slots(+Classes, +P, +Pos, +Bit): the slots of every class's instances, a
%   class at a time (P the position of the first of Classes)
class_slots([], _, _, _).
class_slots([_-M|T], P, Pos, Bit) :-
    B is 1 << (P - 1),
    instance_slots(M, P, B, Pos, Bit),
    P1 is P + 1,
    class_slots(T, P1, Pos, Bit).

instance_slots(M, P, B, Pos, Bit) :-
    (   M =:= 0
    ->  true
    ;   I is lsb(M),
        arg(I, Pos, P),
        arg(I, Bit, B),
        M1 is M xor (1 << I),
        instance_slots(M1, P, B, Pos, Bit)
    ).

%   the free slots I..Cap hold 0
zero_slots(I, Cap, Pos, Bit) :-
    (   I > Cap
    ->  true
    ;   arg(I, Pos, 0),
        arg(I, Bit, 0),
        I1 is I + 1,
        zero_slots(I1, Cap, Pos, Bit)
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
        clear_predictive(C1, Count, PM, NotE0),
        nb_setarg(1, NE0, Count),
        NotE = NotE0
    ;   ix_attrs(Ix, Attrs),
        target_nexts(Ix, Cell, Classes),
        not_predictive(NCells, Attrs, Classes, NotE),
        nb_setarg(Cell, NEs, ne(Count, NotE))
    ).

%   clear_predictive(+I, +Count, +PM, +NotE): instances I..Count taken out of NotE's
%   cell j wherever their cell j equals their class (PM's masks), a cell at a time in
%   place in the index (nb_setarg/3: only the cells of their masks change and are
%   copied; the record is not copied whole, as a fresh copy put back in the index
%   was, every cell's integer, at every rebuild of the cell)
clear_predictive(I, Count, PM, NotE) :-
    (   I > Count
    ->  true
    ;   arg(I, PM, M),
        NotBit is \ (1 << I),
        clear_cells(M, NotBit, NotE),
        I1 is I + 1,
        clear_predictive(I1, Count, PM, NotE)
    ).

clear_cells(M, NotBit, NotE) :-
    (   M =:= 0
    ->  true
    ;   J is lsb(M),
        arg(J, NotE, NE0),
        NE is NE0 /\ NotBit,
        nb_setarg(J, NotE, NE),
        M1 is M xor (1 << J),
        clear_cells(M1, NotBit, NotE)
    ).

%   Classes is a list (a short one, scanned per value) or an assoc (a long one: a scan
%   per value would make the work values x classes)
not_predictive(NCells, Attrs, Classes0, NotE) :-
    (   longer_than(Classes0, 16)
    ->  list_to_assoc(Classes0, Classes)
    ;   Classes = Classes0
    ),
    numlist_or_empty(NCells, Js),
    maplist(ne_bits(Attrs, Classes), Js, NEs),
    NotE =.. [e|NEs].

ne_bits(Attrs, Classes, J, NE) :-
    arg(J, Attrs, VB),
    foldl(pred_bits(Classes), VB, 0, E),
    NE is \ E.

pred_bits(Classes, V-B, E0, E) :-
    (   class_bits_of(V, Classes, C) -> E is E0 \/ (B /\ C) ; E = E0 ).

class_bits_of(V, Classes, C) :-
    (   is_list(Classes) -> memberchk(V-C, Classes) ; get_assoc(V, Classes, C) ).
