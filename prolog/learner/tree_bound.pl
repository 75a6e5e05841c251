/*  LEAD1 world-model learner: a lower bound on a cell's smallest tree depth.
*/
:- module(tree_bound,
          [ depth_bound/4,              % +Ix, +Ctx, -Bound, -Sigs
            hitting_bound/5,            % +Ix, +Ctx, +Cap, -Bound, -Wits
            hittable/4,                 % +Sets, +B, +Cx, +Steps
            below_bound/4,              % +S, +R, +Path, +Ctx
            neighbour_groups/2          % +Ix, -Groups
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(yall)).
:- use_module(tree_index).
:- use_module(tree_node).
:- use_module('../record_arg').
:- set_prolog_flag(optimise, true).   % arithmetic compiled inline (this file only)

/** <module> A lower bound on the depth of a cell's consistent trees, from sensitivity

`--max-depth auto` (tree_search:auto_cell/3) looks for a cell's smallest depth with a
consistent tree; the searches that fail just below it are most of its work. This module
gives a lower bound on that depth without a search, so that no depth below it is tried.

**The bound.** Two stored instances x and y are *neighbours at attribute J* if they take
the same value at every attribute (cell or action) but J. Take any tree the search can
give at any MaxDepth (tree_search:solve/5): every node tests one attribute and sends an
instance down the branch of its value (or to the `other` leaf, one leaf for a group of
values); a leaf is class(K) (predicts K), or copy(C) (predicts cell C's value: the
paper's predictive cell, or with the frame rule the cell itself). A guarded leaf's tests
(tree_search:guarded_leaf/4) are made after the search and are no split of it: the
depth the search bounds (tree_node:searched_depth/2) does not count them. Now let x and
y be neighbours at J with different classes (next labels of the cell). If no node on
x's path tests J, y takes every branch x takes (every test on the path is on an
attribute where they agree) and reaches x's leaf; a class leaf, or a copy of a cell
other than J, then predicts the same label for both, and one of them is mispredicted.
So in a consistent tree, J is tested on x's path, or x's leaf is copy(J). Let A(x) be
the attributes at which x has a neighbour of another class: a consistent tree tests at
least |A(x)| - 1 of them on x's path, and all |A(x)| unless x's leaf can be copy(C) for
some C in A(x) that is not tested on the path. That needs C a cell (the action is never
copied), x's class equal to x's value at C, and the same of every neighbour y of x at C
(y reaches the same leaf: its class must be its value at C). The bound on x is |A(x)|,
less 1 if some C in A(x) passes that test; the cell's bound is the largest over its
instances, and no tree of a smaller depth is consistent: a search at a smaller MaxDepth
fails (the search is complete). It needs neighbours: on all 2^n states of a Boolean
network (or a large part of them) it is often the smallest depth itself; on states
sampled from 2^53 there are next to none, and the bound is 0.

**Cost.** The groups of neighbours do not depend on the target cell: they are found once
for an index (neighbour_groups/2, kept in the index for its instance count) by sorting
on keys, not by comparing pairs: instances that differ at one attribute of a set of
attributes agree on every attribute of one of its halves, so the instances are grouped by
the values of one half and, within each group of two or more, by the values of the
other half's attributes, recursively, down to single attributes; the same with the
halves swapped. Keys are parts of the packed percept (tree_index's 4 bits a cell), so a
level is one keysort of the instances; a group of at most 12 is compared pair by pair
instead (the attributes at which two differ alone, from the XOR of their integers). On
sampled states the first level leaves next to no group. The groups hold each instance
at most once per attribute (memory bounded by instances x attributes, reached only
where every instance has a neighbour at every attribute). Per cell, depth_bound/4 reads
every group once: the instances' classes compared within it, into each instance's A(x)
and copyable attributes, and those into signatures (the distinct pairs, with the set of
instances of each) for below_bound/4.

**Subsets.** The same count bounds the tree of a subset S of a node, Path the tests
from the root to it: an attribute J not tested on Path leaves x's neighbours at J in S
(they agree with x at every attribute but J, so at every test of Path), so S's tree
must tell them apart too; the attributes tested on Path are left out of A(x). A subset
that needs more tests than its remaining depth fails without a search (tree_search:
solve/5); at the root that is the cell's bound.

**Sparse samples: the hitting-set bound** (hitting_bound/5). The argument above holds
for any y of another class, not only a neighbour: if no node on x's path tests an
attribute of diff(x, y), the attributes at which they differ, y reaches x's leaf, so
the path meets diff(x, y) or x's leaf is copy(C) for a C in it (a cell whose value in x
is x's class). So the attributes on x's path, with the copied cell, are a hitting set of
the sets diff(x, y), y of another class, and the path has at least the smallest such
set's size, less one if it can hold a copyable cell. On states sampled from 2^35, where
no two differ at one attribute, these sets have 5 to 10 attributes, and a positive of
remy_tumorigenesis's E2F1_high (a conjunction of 7 literals and of RAS or of two more)
needs 7 or 8 tests where sensitivity gives 0. Exact on all of x's 80,000 sets it would
cost too much, so it is computed on a subfamily, which bounds it from below: the sets of
x's nearest instances of other classes (a bit-sliced count, over the instance sets, of
the attributes at which each differs from x: a few operations on sets per attribute),
the smallest hitting set of those (a branch and bound with a step budget, past which it
answers "hittable", the answer that bounds nothing), and, while that set leaves
instances of other classes in x's cube (those agreeing with x at its attributes), their
sets added and the search made again: the nearest instances are often hit by random
attributes, the instances a hitting set misses need the attributes it left out. x is
taken among the first instances of the cell's smallest class (a conjunction's few
positives; which ones changes the work, never the bound's soundness). On a subset, the
sets that no test of Path meets are those of instances in the subset (they agree with x
at every test of Path), and a subset none of whose hitting sets costs at most its
remaining depth fails without a search (below_bound/4). It is computed only where the
search at the bound found a tree deeper than one more than the sensitivity bound.
*/

%!  depth_bound(+Ix, +Ctx, -Bound:nonneg, -Sigs) is det.
%
%   A lower bound on the depth of every tree consistent with the instances of index Ix
%   for the cell of Ctx (tree_node:cell_ctx/8), with the leaves and tests of any search
%   order: the largest, over the instances, of the attributes at which the instance has
%   a neighbour of another class, less one where a copy leaf could read one of them (see
%   the module's header). Sigs: the instances' signatures for below_bound/4, `none`
%   where no instance has such a neighbour.
depth_bound(Ix, Ctx, Bound, Sigs) :-
    neighbour_groups(Ix, Groups),
    (   Groups == []
    ->  Bound = 0, Sigs = none
    ;   ix_count(Ix, Count),
        ix_ncells(Ix, NCells),
        ctx_class_of(Ctx, CL),
        Sz is Count + 1,
        length(Zs, Sz), maplist(=(0), Zs),
        Sens =.. [s|Zs],                % Sens[x]: bit J for every J in A(x)
        Copy =.. [c|Zs],                % Copy[x]: bit J where x's leaf could copy J
        groups_sensitivity(Groups, NCells, CL, Sens, Copy),
        signatures(Count, Sens, Copy, Sigs0),
        (   Sigs0 = [s(Bound, _, _, _)|_]
        ->  Sigs = Sigs0
        ;   Bound = 0, Sigs = none
        )
    ).

%   signatures(+Count, +Sens, +Copy, -Sigs): s(B, A, C, Bits) for every distinct pair
%   A = A(x), C = the attributes of A(x) x's leaf could copy, Bits the instances that
%   have it, B their bound (popcount(A), less 1 if C is not 0), largest B first
signatures(Count, Sens, Copy, Sigs) :-
    sig_pairs(1, Count, Sens, Copy, Pairs),
    keysort(Pairs, Sorted),
    group_pairs_by_key(Sorted, Grouped),
    keyed_sigs(Grouped, Keyed),
    keysort(Keyed, KSorted),
    pairs_values(KSorted, Sigs).

%   (A-C)-I for every instance I..Count with a neighbour of another class
sig_pairs(I, Count, Sens, Copy, Pairs) :-
    (   I > Count
    ->  Pairs = []
    ;   arg(I, Sens, A),
        I1 is I + 1,
        (   A =:= 0
        ->  sig_pairs(I1, Count, Sens, Copy, Pairs)
        ;   arg(I, Copy, C0),
            C is C0 /\ A,
            Pairs = [(A-C)-I|Pairs1],
            sig_pairs(I1, Count, Sens, Copy, Pairs1)
        )
    ).

%   -B-s(B, A, C, Bits) for every signature, keyed for largest B first
keyed_sigs([], []).
keyed_sigs([(A-C)-Is|Gs], [NB-s(B, A, C, Bits)|Ks]) :-
    sig_value(A, C, B),
    ids_bits_or(Is, 0, Bits),
    NB is -B,
    keyed_sigs(Gs, Ks).

ids_bits_or([], B, B).
ids_bits_or([I|Is], B0, B) :-
    B1 is B0 \/ (1 << I),
    ids_bits_or(Is, B1, B).

sig_value(A, C, B) :-
    (   C =:= 0 -> B is popcount(A) ; B is popcount(A) - 1 ).

%!  below_bound(+S, +R, +Path, +Ctx) is semidet.
%
%   No tree of at most R more tests is consistent on the subset S (Path the tests from
%   the root to S, J-V pairs): some instance x of S has more than R attributes, none
%   tested on Path, at which it has a neighbour of another class (less one if its leaf
%   could copy one of them). Sound for the same reason as the root's bound: for J not
%   tested on Path, x's neighbours at J take Path's values too (they agree with x but at
%   J), so they are in S, and S's tree must tell them apart; a copy of C needs x's
%   neighbours at C in S, which they are. Fails at once without a bound (ctx `bound`
%   `none`) or where no signature's bound at the root exceeds R.
below_bound(S, R, Path, Ctx) :-
    (   ctx_bound(Ctx, Sigs),
        Sigs = [s(B0, _, _, _)|_],
        B0 > R,
        untested(Path, NT),
        over_bound(Sigs, S, R, NT)
    ->  true
    ;   ctx_hitting(Ctx, Wits),
        Wits = [w(B1, _, _, _)|_],
        B1 > R,
        untested(Path, NT),
        below_hitting(Wits, S, R, NT)
    ).

%   untested(+Path, -NT): the mask of the attributes no test of Path is on
untested(Path, NT) :-
    path_mask(Path, 0, T),
    NT is \ T.

path_mask([], T, T).
path_mask([J-_|Ps], T0, T) :-
    T1 is T0 \/ (1 << J),
    path_mask(Ps, T1, T).

%   the signatures come largest root bound first: none after one of at most R can exceed R
over_bound([s(B0, A, C, Bits)|Sigs], S, R, NT) :-
    B0 > R,
    (   S /\ Bits =\= 0,
        A1 is A /\ NT,
        C1 is C /\ NT,
        sig_value(A1, C1, B),
        B > R
    ->  true
    ;   over_bound(Sigs, S, R, NT)
    ).

groups_sensitivity([], _, _, _, _).
groups_sensitivity([G|Gs], NCells, CL, Sens, Copy) :-
    group_sensitivity(NCells, CL, Sens, Copy, G),
    groups_sensitivity(Gs, NCells, CL, Sens, Copy).

%   one group J-IdVs (Id-V pairs, V the instance's value at J): the instances agree
%   everywhere but at J
group_sensitivity(NCells, CL, Sens, Copy, J-IdVs) :-
    Bit is 1 << J,
    (   IdVs = [I1-V1, I2-V2]           % most groups: two values (a Boolean network's)
    ->  arg(I1, CL, K1), arg(I2, CL, K2),
        (   K1 \== K2
        ->  add_bit(Sens, Bit, I1), add_bit(Sens, Bit, I2),
            (   J =< NCells, V1 == K1, V2 == K2
            ->  add_bit(Copy, Bit, I1), add_bit(Copy, Bit, I2)
            ;   true
            )
        ;   true
        )
    ;   maplist(member_vk(CL), IdVs, VKs),
        (   J =< NCells, maplist(copies, VKs)
        ->  maplist(add_vk_bit(Copy, Bit), VKs)
        ;   true
        ),
        sensitive(VKs, VKs, Sens, Bit)
    ).

member_vk(CL, Id-V, vk(Id, V, K)) :-
    arg(Id, CL, K).

copies(vk(_, V, K)) :- V == K.

add_vk_bit(T, Bit, vk(Id, _, _)) :-
    add_bit(T, Bit, Id).

add_bit(T, Bit, Id) :-
    arg(Id, T, M0),
    M is M0 \/ Bit,
    setarg(Id, T, M).

%   every instance with a neighbour in the group of another value and another class
sensitive([], _, _, _).
sensitive([X|Xs], All, Sens, Bit) :-
    X = vk(Id, V, K),
    (   member(vk(_, V1, K1), All), V1 \== V, K1 \== K
    ->  add_bit(Sens, Bit, Id)
    ;   true
    ),
    sensitive(Xs, All, Sens, Bit).

%!  neighbour_groups(+Ix, -Groups:list) is det.
%
%   Groups is a list of J-IdVs, IdVs the instances (two or more, in no set order) that
%   agree at every attribute but J, as Id-V pairs (V the instance's value at J): every
%   maximal such set of every attribute J. Kept in the index for its count (tree_index
%   `neighbours`), made again once instances were added.
neighbour_groups(Ix, Groups) :-
    ix_count(Ix, Count),
    ix_neighbours(Ix, Cached),
    (   Cached = nb(Count, Groups0)
    ->  Groups = Groups0
    ;   make_groups(Ix, Groups1),
        nb_set_neighbours_of_ix(nb(Count, Groups1), Ix),
        ix_neighbours(Ix, nb(_, Groups))
    ).

make_groups(Ix, Groups) :-
    ix_count(Ix, Count),
    ix_nattrs(Ix, NAttrs),
    ix_ncells(Ix, NCells),
    ix_instances(Ix, IMs),
    (   Count < 2
    ->  Groups = []
    ;   numlist(1, NAttrs, Attrs),
        (   packed_codes(Count, NCells, IMs, Codes)
        ->  KeyFn = packed(NCells, IMs),
            (   few_attributes(NAttrs)
            ->  foldl(one_attr_groups(Codes, NCells, IMs), Attrs, Groups, [])
            ;   groups(Attrs, Codes, KeyFn, Groups, [])
            )
        ;   KeyFn = terms(NCells, IMs),
            numlist(1, Count, Codes),
            groups(Attrs, Codes, KeyFn, Groups, [])
        )
    ).

%   With at most this many attributes the groups are found an attribute at a time, each
%   one keysort of all the instances on the other attributes (one_attr_groups/6): fewer
%   sorts and lists than halving (groups/5), whose levels pay off over many attributes
%   (a sort per attribute would be 53 of 80,000 instances on grieco_mapk). The groups
%   are the same (each maximal group once); their order differs, which depth_bound/4,
%   a union over them, does not read.
few_attributes(NAttrs) :-
    NAttrs =< 16.

%   one_attr_groups(+Codes, +NCells, +IMs, +J, -G0, ?G): the groups of attribute J: the
%   instances keyed by their bits outside J, sorted, and each run of two or more
%   emitted as it is met (most instances have no neighbour at J: no list of every run)
one_attr_groups(Codes, NCells, IMs, J, G0, G) :-
    attr_mask(NCells, J, 0, MJ),
    Mask is \ MJ,
    masked_ids(Codes, Mask, Keyed),
    keysort(Keyed, Sorted),
    sorted_groups(Sorted, J, NCells, IMs, G0, G).

masked_ids([], _, []).
masked_ids([X-I|T], Mask, [K-I|KT]) :-
    K is X /\ Mask,
    masked_ids(T, Mask, KT).

sorted_groups([], _, _, _, G, G).
sorted_groups([K-I|T], J, NCells, IMs, G0, G) :-
    same_run(T, K, Is, Rest),
    (   Is == []
    ->  G1 = G0
    ;   ids_values([I|Is], J, NCells, IMs, IdVs),
        G0 = [J-IdVs|G1]
    ),
    sorted_groups(Rest, J, NCells, IMs, G1, G).

%   id_value/4 of instances Ids at J
ids_values([], _, _, _, []).
ids_values([Id|Ids], J, NCells, IMs, [Id-V|IdVs]) :-
    arg(Id, IMs, im(A, _, P)),
    (   J =< NCells -> arg(J, P, V) ; V = A ),
    ids_values(Ids, J, NCells, IMs, IdVs).

same_run([K1-I|T], K, Is, Rest) :-
    K1 =:= K,
    !,
    Is = [I|Is1],
    same_run(T, K, Is1, Rest).
same_run(Rest, _, [], Rest).

%   packed_codes(+Count, +NCells, +IMs, -Codes): Codes = [X1-1, ..., XCount-Count], Xi
%   instance i as one integer: its packed percept (tree_index: cell j at bits 4j..4j+3)
%   and above it the action's number (in order of appearance), so that a key over a set
%   of attributes is one AND; fails if the percepts are not packed (more than 15
%   labels: the last instance is packed only if every other is)
packed_codes(Count, NCells, IMs, Codes) :-
    NCells >= 1,
    arg(Count, IMs, im(_, PL, _)),
    integer(PL),
    Shift is 4 * (NCells + 1),
    packed_codes(1, Count, IMs, Shift, [], Codes).

packed_codes(I, Count, IMs, Shift, As0, Codes) :-
    (   I > Count
    ->  Codes = []
    ;   arg(I, IMs, im(A, Packed, _)),
        (   nth1(N, As0, A) -> As = As0 ; append(As0, [A], As), length(As, N) ),
        X is Packed \/ (N << Shift),
        Codes = [X-I|Codes1],
        I1 is I + 1,
        packed_codes(I1, Count, IMs, Shift, As, Codes1)
    ).

%   groups(+Attrs, +Items, +KeyFn, -Groups, ?Tail): Items (two or more instances, X-I
%   pairs if packed, else instance numbers I) agree at every attribute outside Attrs;
%   the groups of Items at the attributes of Attrs
groups([J], Items, KeyFn, [J-IdVs|T], T) :-
    !,
    maplist(id_value(J, KeyFn), Items, IdVs).
groups(_, Items, packed(NCells, IMs), G, T) :-
    small_group(Items, 12),
    !,                                  % few: compared pair by pair, not split again
    pair_attrs(Items, NCells, [], Js0),
    sort(Js0, Js),
    foldl(attr_group(Items, packed(NCells, IMs)), Js, G, T).
groups(Attrs, Items, KeyFn, G, T) :-
    length(Attrs, N),
    H is N // 2,
    length(A, H),
    append(A, B, Attrs),
    same_key(Items, A, KeyFn, GroupsA), % agree on A: they may differ at one of B
    foldl(sub_groups(B, KeyFn), GroupsA, G, G1),
    same_key(Items, B, KeyFn, GroupsB),
    foldl(sub_groups(A, KeyFn), GroupsB, G1, T).

small_group([], _).
small_group([_|T], N) :- N > 0, N1 is N - 1, small_group(T, N1).

%   pair_attrs(+Items, +NCells, +Js0, -Js): the attributes at which two of Items differ
%   alone (Items agree outside the attributes of the call)
pair_attrs([], _, Js, Js).
pair_attrs([X-_|T], NCells, Js0, Js) :-
    foldl(pair_attr(X, NCells), T, Js0, Js1),
    pair_attrs(T, NCells, Js1, Js).

pair_attr(X, NCells, Y-_, Js0, Js) :-
    D is X xor Y,
    Low is lsb(D),
    J is Low // 4,
    (   J =< NCells
    ->  (   D /\ \ (15 << (4 * J)) =:= 0 -> Js = [J|Js0] ; Js = Js0 )
    ;   J1 is NCells + 1,                 % the action: every bit above the cells
        Js = [J1|Js0]
    ).

%   the groups of Items that agree everywhere but at J
attr_group(Items, KeyFn, J, G0, G) :-
    KeyFn = packed(NCells, _),
    attr_mask(NCells, J, 0, MJ),
    Mask is \ MJ,
    masked(Items, Mask, Keyed),
    keysort(Keyed, Sorted),
    group_pairs_by_key(Sorted, KGs),
    foldl(two_or_more, KGs, Groups, []),
    foldl(emit_group(J, KeyFn), Groups, G0, G).

emit_group(J, KeyFn, Items, [J-IdVs|G], G) :-
    maplist(id_value(J, KeyFn), Items, IdVs).

sub_groups(Attrs, KeyFn, Items, G0, G) :-
    groups(Attrs, Items, KeyFn, G0, G).

id_value(J, KeyFn, Item, Id-V) :-
    arg(2, KeyFn, IMs),
    arg(1, KeyFn, NCells),
    (   Item = _-Id -> true ; Id = Item ),
    arg(Id, IMs, im(A, _, P)),
    (   J =< NCells -> arg(J, P, V) ; V = A ).

%   same_key(+Items, +Attrs, +KeyFn, -Groups): the groups of two or more of Items that
%   agree at every attribute of Attrs
same_key(Items, Attrs, packed(NCells, _), Groups) :-
    !,
    foldl(attr_mask(NCells), Attrs, 0, Mask),
    masked(Items, Mask, Keyed),
    keysort(Keyed, Sorted),
    group_pairs_by_key(Sorted, KGs),
    foldl(two_or_more, KGs, Groups, []).
same_key(Items, Attrs, terms(NCells, IMs), Groups) :-
    maplist(term_key(Attrs, NCells, IMs), Items, Keyed),
    keysort(Keyed, Sorted),
    group_pairs_by_key(Sorted, KGs),
    foldl(two_or_more, KGs, Groups, []).

%   the bits of attribute J in an instance's integer (the action: every bit above the cells)
attr_mask(NCells, J, M0, M) :-
    (   J =< NCells
    ->  M is M0 \/ (15 << (4 * J))
    ;   M is M0 \/ \ ((1 << (4 * (NCells + 1))) - 1)
    ).

%   Item keyed by its bits in Mask, the item kept whole
masked([], _, []).
masked([X-I|T], Mask, [K-(X-I)|KT]) :-
    K is X /\ Mask,
    masked(T, Mask, KT).

term_key(Attrs, NCells, IMs, Id, K-Id) :-
    arg(Id, IMs, im(A, _, P)),
    maplist(attr_value(NCells, P, A), Attrs, K).

attr_value(NCells, P, A, J, V) :-
    (   J =< NCells -> arg(J, P, V) ; V = A ).

two_or_more(_-Ids, G0, G) :-
    (   Ids = [_, _|_] -> G0 = [Ids|G] ; G0 = G ).

                 /*******************************
                 *     THE HITTING-SET BOUND    *
                 *******************************/

%!  hitting_bound(+Ix, +Ctx, +Cap, -Bound:nonneg, -Wits) is det.
%
%   A lower bound on the depth of every tree consistent with the instances of index Ix
%   for the cell of Ctx, at most Cap, from the sets of attributes at which an instance
%   differs from the instances of other classes (see the module's header): the largest,
%   over a few instances x of the cell's smallest class, of the smallest hitting set of
%   the sets of x's nearest instances of other classes (less one where it holds an
%   attribute x's leaf could copy). Wits: the instances' sets for below_bound/4, largest
%   bound first, `none` where no instance needs a test.
hitting_bound(Ix, Ctx, Cap, Bound, Wits) :-
    ctx_classes(Ctx, Classes),
    (   Classes = [_, _|_]
    ->  ix_count(Ix, Count),
        All is (1 << (Count + 1)) - 2,
        map_list_to_pairs([_-B, N]>>(N is popcount(B)), Classes, Sized),
        keysort(Sized, [_-(_-Few)|_]),
        Others is All /\ \ Few,
        hitting_instances(NX),
        first_bits(Few, NX, Xs),
        family_form(Ix, Others, Form),
        witnesses(Xs, Ix, Ctx, Others-Form, Cap, 0, Bound, Ws0),
        (   Ws0 == []
        ->  Wits = none
        ;   map_list_to_pairs([w(B, _, _, _), K]>>(K is -B), Ws0, Keyed),
            keysort(Keyed, KSorted),
            pairs_values(KSorted, Wits)
        )
    ;   Bound = 0, Wits = none
    ).

%   the instances of the smallest class whose sets are searched (each costs a few
%   operations on the instance sets per attribute, hitting_family/6, and a branch and
%   bound), and how many of the nearest instances of other classes give x's sets
hitting_instances(24).
near_count(96).

%   steps(-Steps): the budget of one hitting-set search (hittable/4): past it the search
%   answers "hittable", which bounds nothing and so is always safe
steps(s(20000)).

first_bits(M, N, Xs) :-
    (   N =:= 0 ; M =:= 0 )
    ->  Xs = []
    ;   X is lsb(M),
        Xs = [X|Xs1],
        M1 is M xor (1 << X),
        N1 is N - 1,
        first_bits(M1, N1, Xs1).

%   witnesses(+Xs, ..., +B0, -B, -Ws): B the largest bound of Xs (at least B0, at most
%   Cap); Ws: w(Bx, XBit, Cx, Sets) for every x that needs a test, Bx its bound
witnesses([], _, _, _, _, B, B, []).
witnesses([X|Xs], Ix, Ctx, Others-Form, Cap, B0, B, Ws) :-
    hitting_family(Ix, Ctx, X, Others, Form, Sets0, Cx),
    (   Sets0 == []
    ->  Ws = Ws1, B1 = B0
    ;   refine_rounds(Rounds),
        refine(Rounds, Sets0, 0, Cap, Ix, X, Others, Cx, Bx, Sets),
        XBit is 1 << X,
        Ws = [w(Bx, XBit, Cx, Sets)|Ws1],
        B1 is max(B0, Bx)
    ),
    witnesses(Xs, Ix, Ctx, Others-Form, Cap, B1, B, Ws1).

%   how often x's sets are completed from its smallest hitting set (refine/10)
refine_rounds(40).

%   refine(+N, +Sets0, +Lo, +Cap, +Ix, +X, +Others, +Cx, -Bx, -Sets): Bx the smallest
%   cost (at least Lo, at most Cap) of a hitting set of Sets; a smallest one found that
%   leaves instances of Others in x's cube (they agree with x at each of its attributes)
%   misses their sets, which are added and the cost searched again, up to N times: the
%   nearest instances alone can often be hit by fewer attributes than all of them
%   (random attributes hit far sets), and the sets of the instances a hitting set
%   misses are those that need the attributes it left out
refine(N, Sets0, Lo, Cap, Ix, X, Others, Cx, Bx, Sets) :-
    min_cost(Sets0, Lo, Cap, Cx, B, H),
    (   H == none                       % Cap reached, or the steps ran out at B
    ->  Bx = B, Sets = Sets0
    ;   N =:= 0
    ->  Bx = B, Sets = Sets0
    ;   cube_others(H, Ix, X, Others, U),
        (   U =:= 0
        ->  Bx = B, Sets = Sets0        % H hits every set: B is x's exact cost
        ;   ix_instances(Ix, IMs),
            arg(X, IMs, IMX),
            first_bits(U, 4, Ys),
            diff_context(Ix, DCx),
            maplist(diff_set(DCx, IMX), Ys, Ds),
            append(Ds, Sets0, Sets1),
            N1 is N - 1,
            refine(N1, Sets1, B, Cap, Ix, X, Others, Cx, Bx, Sets)
        )
    ).

%   min_cost(+Sets, +Lo, +Cap, +Cx, -B, -H): B the smallest cost from Lo up of a
%   hitting set H of Sets; H = none if B = Cap is reached first, or if the search at B
%   ran out of steps (every cost below B is proved too small: B is still a bound)
min_cost(Sets, Lo, Cap, Cx, B, H) :-
    (   Lo >= Cap
    ->  B = Cap, H = none
    ;   steps(Steps),
        (   hitting_set(Sets, Lo, Cx, Steps, 0, H0)
        ->  B = Lo,
            (   arg(1, Steps, N), N =< 0 -> H = none ; H = H0 )
        ;   Lo1 is Lo + 1,
            min_cost(Sets, Lo1, Cap, Cx, B, H)
        )
    ).

%   the instances of Others that agree with x at every attribute of H
cube_others(H, Ix, X, Others, U) :-
    ix_ncells(Ix, NCells),
    ix_attrs(Ix, Attrs),
    ix_instances(Ix, IMs),
    arg(X, IMs, im(A, _, P)),
    cube_others(H, NCells, Attrs, A, P, Others, U).

cube_others(H, NCells, Attrs, A, P, U0, U) :-
    (   H =:= 0 ; U0 =:= 0 )
    ->  U = U0
    ;   J is lsb(H),
        H1 is H xor (1 << J),
        arg(J, Attrs, VB),
        (   J =< NCells -> arg(J, P, V) ; V = A ),
        memberchk(V-Eq, VB),
        U1 is U0 /\ Eq,
        cube_others(H1, NCells, Attrs, A, P, U1, U).

%   hitting_family(+Ix, +Ctx, +X, +Others, +Form, -Sets, -Cx): Sets the minimal ones of
%   the sets of attributes (bit J for attribute J) at which x differs from its nearest
%   instances of Others, smallest first; Cx the cells x's leaf could copy (those whose
%   value in x is its class). Form: how the sets are made (family_form/3)
hitting_family(Ix, Ctx, X, Others, Form, Sets, Cx) :-
    ix_nattrs(Ix, NAttrs),
    ix_ncells(Ix, NCells),
    ix_attrs(Ix, Attrs),
    ix_instances(Ix, IMs),
    arg(X, IMs, IMX),
    near_count(Near),
    (   NAttrs =< 15,                   % every instance within the counter's distance
        popcount(Others) =< Near
    ->  Ys = Others                     % (what nearest/6 would find: all of them)
    ;   count_diffs(1, NAttrs, NCells, Attrs, IMX, Others, c(0, 0, 0, 0, 0), Cnt),
        nearest(1, Cnt, Others, Near, 0, Ys)
    ),
    near_minimal(Form, Ys, Others, IMX, Sets0),
    form_bits(Form, Sets0, Sets),
    ctx_class_of(Ctx, CL),
    arg(X, CL, K),
    IMX = im(_, _, PX),
    copy_mask(1, NCells, PX, K, 0, Cx).

%   count_diffs: a bit-sliced counter over the instances of Others (Cnt = c(C0, C1, C2,
%   C3, Over): bit i of instance y's count in Ci, Over past 15) of the attributes at
%   which y differs from x: one pass of a few operations on sets per attribute, not one
%   comparison per instance
count_diffs(J, NAttrs, NCells, Attrs, IMX, Others, C0, C) :-
    (   J > NAttrs
    ->  C = C0
    ;   arg(J, Attrs, VB),
        IMX = im(A, _, P),
        (   J =< NCells -> arg(J, P, V) ; V = A ),
        memberchk(V-Eq, VB),
        D is Others /\ \ Eq,
        add_count(D, C0, C1),
        J1 is J + 1,
        count_diffs(J1, NAttrs, NCells, Attrs, IMX, Others, C1, C)
    ).

add_count(D, c(C0, C1, C2, C3, Ov), c(N0, N1, N2, N3, NOv)) :-
    N0 is C0 xor D, K0 is C0 /\ D,
    N1 is C1 xor K0, K1 is C1 /\ K0,
    N2 is C2 xor K1, K2 is C2 /\ K1,
    N3 is C3 xor K2, K3 is C3 /\ K2,
    NOv is Ov \/ K3.

%   nearest(+D, +Cnt, +Others, +Near, +Ys0, -Ys): the instances of Others at a distance
%   of at most D, D raised until there are Near of them (or 15)
nearest(D, Cnt, Others, Near, Ys0, Ys) :-
    (   D > 15
    ->  Ys = Ys0
    ;   at_count(D, Cnt, Others, AtD),
        Ys1 is Ys0 \/ AtD,
        (   ( Ys1 =:= Others ; popcount(Ys1) >= Near )  % (all of them: none to add)
        ->  Ys = Ys1
        ;   D1 is D + 1,
            nearest(D1, Cnt, Others, Near, Ys1, Ys)
        )
    ).

at_count(D, c(C0, C1, C2, C3, Ov), Others, M) :-
    M0 is Others /\ \ Ov,
    bit_match(D, 0, C0, M0, M1),
    bit_match(D, 1, C1, M1, M2),
    bit_match(D, 2, C2, M2, M3),
    bit_match(D, 3, C3, M3, M).

bit_match(D, I, Ci, M0, M) :-
    (   D /\ (1 << I) =\= 0 -> M is M0 /\ Ci ; M is M0 /\ \ Ci ).

%   diff_context(+Ix, -DCx): what diff_set/4 reads, d(NCells, IMs, Ones, Steps): the
%   nibble positions and compress steps of the packed percepts
diff_context(Ix, d(NCells, IMs, Ones, Steps)) :-
    ix_ncells(Ix, NCells),
    ix_instances(Ix, IMs),
    ix_ones(Ix, Ones),
    NC1 is NCells + 1,                  % the action's nibble too (nibble_diff/7)
    nibble_steps(NC1, Steps).

%   family_form(+Ix, +Others, -Form): how the families' sets are made before the minimal
%   ones are kept (the same sets in the same order either way: the sizes and set
%   operations are the same in both forms):
%     - nibbles(Os, DCx) where every percept is packed (the last one is packed only if
%       every other is): attribute J at bit 4J, from the packed percepts (nibble_diff/7),
%       compressed to bit J for the few sets kept; Os the o(Y, Code, Action) of the
%       instances Y of Others in order, read once for every x, or `none` where Others
%       holds more than 4 x near_count/1 (each x's nearest, a few of many, are then
%       read from the index: no walk of all of them for each)
%     - bits(DCx): diff_set/4, cell by cell where a percept is not packed
family_form(Ix, Others, Form) :-
    ix_count(Ix, Count),
    diff_context(Ix, DCx),
    DCx = d(_, IMs, _, _),
    arg(Count, IMs, im(_, CL, _)),
    (   CL \== none
    ->  Form = nibbles(Os, DCx),
        (   near_count(Near),
            popcount(Others) =< 4 * Near
        ->  I0 is lsb(Others), IH is msb(Others),
            other_codes(I0, IH, Others, IMs, Os)
        ;   Os = none                   % many: each x's nearest read from the index
        )
    ;   Form = bits(DCx)
    ).

other_codes(I, IH, Others, IMs, Os) :-
    (   I > IH
    ->  Os = []
    ;   getbit(Others, I) =:= 1
    ->  arg(I, IMs, im(A, C, _)),
        Os = [o(I, C, A)|Os1],
        I1 is I + 1,
        other_codes(I1, IH, Others, IMs, Os1)
    ;   I1 is I + 1,
        other_codes(I1, IH, Others, IMs, Os)
    ).

%   form_bits(+Form, +Sets0, -Sets): the sets of Form as attribute bits
form_bits(bits(_), Sets, Sets).
form_bits(nibbles(_, d(_, _, _, Steps)), Sets0, Sets) :-
    maplist(nibbles_bits(Steps), Sets0, Sets).

%   near_minimal(+Form, +Ys, +Others, +IMX, -Sets): the minimal ones of the sets of
%   attributes (in Form) at which x differs from the instances Y of Ys (a subset of
%   Others), by size, then by the first Y that has the set: the order of a stable sort
%   by size of every Y's set, in which the minimal ones are those with no subset kept
%   before them. Each Y's set is kept or dropped as it is made (min_add/4), so no list of
%   them is made or sorted: only the few kept are, at the end.
near_minimal(bits(DCx), Ys, _, IMX, Sets) :-
    bit_list(Ys, YL),
    bits_minimal(YL, DCx, IMX, [], Kept),
    kept_sets(Kept, Sets).
near_minimal(nibbles(Os, d(NCells, IMs, Ones, _)), Ys, Others, im(AX, CX, _), Sets) :-
    ABit is 1 << (4 * (NCells + 1)),
    (   Os == none
    ->  bit_list(Ys, YL),
        index_nibble_minimal(YL, IMs, CX, AX, Ones, ABit, [], Kept)
    ;   Ys =:= Others
    ->  all_nibble_minimal(Os, CX, AX, Ones, ABit, [], Kept)
    ;   some_nibble_minimal(Os, Ys, CX, AX, Ones, ABit, [], Kept)
    ),
    kept_sets(Kept, Sets).

index_nibble_minimal([], _, _, _, _, _, K, K).
index_nibble_minimal([Y|Ys], IMs, CX, AX, Ones, ABit, K0, K) :-
    arg(Y, IMs, im(AY, CY, _)),
    nibble_diff(CX, AX, CY, AY, Ones, ABit, E),
    min_add(K0, E, Y, K1),
    index_nibble_minimal(Ys, IMs, CX, AX, Ones, ABit, K1, K).

bits_minimal([], _, _, K, K).
bits_minimal([Y|Ys], DCx, IMX, K0, K) :-
    diff_set(DCx, IMX, Y, D),
    min_add(K0, D, Y, K1),
    bits_minimal(Ys, DCx, IMX, K1, K).

all_nibble_minimal([], _, _, _, _, K, K).
all_nibble_minimal([o(Y, CY, AY)|Os], CX, AX, Ones, ABit, K0, K) :-
    nibble_diff(CX, AX, CY, AY, Ones, ABit, E),
    min_add(K0, E, Y, K1),
    all_nibble_minimal(Os, CX, AX, Ones, ABit, K1, K).

some_nibble_minimal([], _, _, _, _, _, K, K).
some_nibble_minimal([o(Y, CY, AY)|Os], Ys, CX, AX, Ones, ABit, K0, K) :-
    (   getbit(Ys, Y) =:= 1
    ->  nibble_diff(CX, AX, CY, AY, Ones, ABit, E),
        min_add(K0, E, Y, K1)
    ;   K1 = K0
    ),
    some_nibble_minimal(Os, Ys, CX, AX, Ones, ABit, K1, K).

%   min_add(+Kept0, +D, +Y, -Kept): Kept0 (D0-Y0 pairs: the minimal sets so far, each
%   with its first Y) with D, first met at Y: dropped if a kept set is a subset of it (a
%   repeat included), else kept and the kept sets it is a subset of dropped
min_add(K0, D, Y, K) :-
    (   kept_subset(K0, D)
    ->  K = K0
    ;   drop_supersets(K0, D, K1),
        K = [D-Y|K1]
    ).

kept_subset([K-_|Ks], D) :-
    (   K /\ \ D =:= 0 -> true ; kept_subset(Ks, D) ).

drop_supersets([], _, []).
drop_supersets([K-Y|Ks], D, Out) :-
    (   D /\ \ K =:= 0
    ->  Out = Out1
    ;   Out = [K-Y|Out1]
    ),
    drop_supersets(Ks, D, Out1).

%   kept_sets(+Kept, -Sets): the kept sets by size, then first Y
kept_sets(Kept, Sets) :-
    sized_keys(Kept, Keyed),
    keysort(Keyed, Sorted),
    pairs_values(Sorted, Sets).

sized_keys([], []).
sized_keys([D-Y|T], [(N-Y)-D|KT]) :-
    N is popcount(D),
    sized_keys(T, KT).

%   nibble_diff(+CX, +AX, +CY, +AY, +Ones, +ABit, -E): the attributes at which two
%   instances differ as a nibble mask (attribute J at bit 4J): the nonzero nibbles of
%   their packed percepts' xor, and ABit, the action's nibble, if their actions differ
nibble_diff(CX, AX, CY, AY, Ones, ABit, E) :-
    Z is CX xor CY,
    Z1 is Z \/ (Z >> 1),
    E0 is (Z1 \/ (Z1 >> 2)) /\ Ones,
    (   AX == AY -> E = E0 ; E is E0 \/ ABit ).

bit_list(M, L) :-
    (   M =:= 0
    ->  L = []
    ;   I is lsb(M),
        L = [I|L1],
        M1 is M xor (1 << I),
        bit_list(M1, L1)
    ).

%   diff_set(+DCx, +IMX, +Y, -D): the attributes at which x and instance Y differ, bit J
%   for cell J and NCells + 1 for the action: from the packed percepts where both are
%   packed (nibble_diff/7 compressed), else cell by cell
diff_set(d(NCells, IMs, Ones, Steps), im(AX, CX, PX), Y, D) :-
    arg(Y, IMs, im(AY, CY, PY)),
    (   CX \== none, CY \== none
    ->  ABit is 1 << (4 * (NCells + 1)),
        nibble_diff(CX, AX, CY, AY, Ones, ABit, E),
        nibbles_bits(Steps, E, D)
    ;   diff_cells(1, NCells, PX, PY, 0, D0),
        (   AX == AY -> D = D0 ; D is D0 \/ (1 << (NCells + 1)) )
    ).

diff_cells(J, NCells, PX, PY, D0, D) :-
    (   J > NCells
    ->  D = D0
    ;   arg(J, PX, V), arg(J, PY, W),
        (   V == W -> D1 = D0 ; D1 is D0 \/ (1 << J) ),
        J1 is J + 1,
        diff_cells(J1, NCells, PX, PY, D1, D)
    ).

copy_mask(J, NCells, PX, K, M0, M) :-
    (   J > NCells
    ->  M = M0
    ;   arg(J, PX, V),
        (   V == K -> M1 is M0 \/ (1 << J) ; M1 = M0 ),
        J1 is J + 1,
        copy_mask(J1, NCells, PX, K, M1, M)
    ).

%!  hittable(+Sets, +B, +Cx, +Steps) is semidet.
%
%   Some set of attributes meets every set of Sets (masks, none 0) at a cost of at most
%   B: its size, less one if it holds an attribute of Cx (the copy leaf reads one, for
%   free: which one does not change the cost). Exact but for Steps (s(N), counted down
%   by the calls): past it the answer is true, the answer that bounds nothing.
hittable(Sets, B, Cx, Steps) :-
    hitting_set(Sets, B, Cx, Steps, 0, _).

%   hitting_set(+Sets, +B, +Cx, +Steps, +H0, -H): H0 and the attributes added to it hit
%   Sets at a cost of at most B (true, with H = H0, once the steps ran out). A branch
%   and bound: a greedy packing of disjoint sets bounds the cost from below (each needs
%   its own attribute); the smallest set's attributes are tried in turn, each tried one
%   left out of the sets of the next.
hitting_set([], _, _, _, H, H) :- !.
hitting_set(Sets, B, Cx, Steps, H0, H) :-
    B >= 0,
    arg(1, Steps, N),
    (   N =< 0
    ->  H = H0
    ;   N1 is N - 1,
        nb_setarg(1, Steps, N1),
        packing(Sets, 0, 0, P, U),
        (   Cx /\ U =\= 0 -> LB is P - 1 ; LB = P ),
        LB =< B,
        smallest_set(Sets, S0),
        branch(S0, Sets, B, Cx, 0, Steps, H0, H)
    ).

packing([], P, U, P, U).
packing([S|Ss], P0, U0, P, U) :-
    (   S /\ U0 =:= 0
    ->  P1 is P0 + 1, U1 is U0 \/ S
    ;   P1 = P0, U1 = U0
    ),
    packing(Ss, P1, U1, P, U).

smallest_set([S|Ss], Min) :-
    foldl([X, M0, M]>>( popcount(X) < popcount(M0) -> M = X ; M = M0 ), Ss, S, Min).

branch(Rem, Sets, B, Cx, F, Steps, H0, H) :-
    Rem =\= 0,
    J is lsb(Rem),
    Bit is 1 << J,
    Rem1 is Rem xor Bit,
    (   Cx /\ Bit =\= 0 -> B1 = B, Cx1 = 0 ; B1 is B - 1, Cx1 = Cx ),
    H1 is H0 \/ Bit,
    (   B1 >= 0,
        unhit(Sets, Bit, F, Sets1),
        hitting_set(Sets1, B1, Cx1, Steps, H1, H2)
    ->  H = H2
    ;   F1 is F \/ Bit,
        branch(Rem1, Sets, B, Cx, F1, Steps, H0, H)
    ).

%   the sets Bit does not meet, without the attributes F (left out of this branch);
%   fails if one is left empty
unhit([], _, _, []).
unhit([S|Ss], Bit, F, Out) :-
    (   S /\ Bit =\= 0
    ->  unhit(Ss, Bit, F, Out)
    ;   S1 is S /\ \ F,
        S1 =\= 0,
        Out = [S1|Out1],
        unhit(Ss, Bit, F, Out1)
    ).

%   the sets no test of the path meets (their instances are in the subset)
untested([], _, []).
untested([D|Ds], NT, Out) :-
    (   D /\ \ NT =:= 0 -> Out = [D|Out1] ; Out = Out1 ),
    untested(Ds, NT, Out1).

%   below_hitting(+Wits, +S, +R, +NT): some witness x in S whose sets that no test of
%   the path meets (NT: the attributes not tested) cannot be hit at a cost of R
below_hitting([w(Bx, XBit, Cx, Sets)|Ws], S, R, NT) :-
    Bx > R,
    (   S /\ XBit =\= 0,
        untested(Sets, NT, Sets1),
        Cx1 is Cx /\ NT,
        steps(Steps),
        \+ hittable(Sets1, R, Cx1, Steps)
    ->  true
    ;   below_hitting(Ws, S, R, NT)
    ).
