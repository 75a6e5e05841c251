/*  LEAD1 world-model learner: a lower bound on a cell's smallest tree depth.
*/
:- module(tree_bound,
          [ depth_bound/4,              % +Ix, +Ctx, -Bound, -Sigs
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
        functor(Sens, s, Sz),           % Sens[x]: bit J for every J in A(x)
        functor(Copy, c, Sz),           % Copy[x]: bit J where x's leaf could copy J
        zero_slots(1, Sz, Sens),
        zero_slots(1, Sz, Copy),
        maplist(group_sensitivity(NCells, CL, Sens, Copy), Groups),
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
    findall((A-C)-I,
            ( between(1, Count, I), arg(I, Sens, A), A =\= 0,
              arg(I, Copy, C0), C is C0 /\ A ),
            Pairs),
    keysort(Pairs, Sorted),
    group_pairs_by_key(Sorted, Grouped),
    findall(NB-s(B, A, C, Bits),
            ( member((A-C)-Is, Grouped),
              sig_value(A, C, B),
              foldl([I, B0, B1]>>(B1 is B0 \/ (1 << I)), Is, 0, Bits),
              NB is -B ),
            Keyed),
    keysort(Keyed, KSorted),
    pairs_values(KSorted, Sigs).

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
    ctx_bound(Ctx, Sigs),
    Sigs = [s(B0, _, _, _)|_],
    B0 > R,
    path_mask(Path, 0, T),
    NT is \ T,
    over_bound(Sigs, S, R, NT).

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

zero_slots(I, N, T) :-
    (   I > N
    ->  true
    ;   arg(I, T, 0),
        I1 is I + 1,
        zero_slots(I1, N, T)
    ).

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
        ->  KeyFn = packed(NCells, IMs)
        ;   KeyFn = terms(NCells, IMs),
            numlist(1, Count, Codes)
        ),
        groups(Attrs, Codes, KeyFn, Groups, [])
    ).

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
