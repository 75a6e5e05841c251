/*  LEAD1 world-model learner: labels that behave alike, for values a split never saw.
*/
:- module(tree_alike,
          [ alike_fill/2,               % +CellTreePairs, -FilledPairs
            alike_fill/3,               % +CellTreePairs, +Order, -FilledPairs
            alike_fill_unguarded/2,     % +CellTreePairs, -FilledPairs
            alike_fill_unguarded/3,     % +CellTreePairs, +Order, -FilledPairs
            unguard/2                   % +Tree, -ContractTree
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(pairs)).
:- use_module(library(ordsets)).
:- use_module(library(yall)).
:- use_module(library(assoc)).
:- use_module(library(error)).
:- use_module('../label_features', [label_feature/3]).

/** <module> Reading an unseen value by the labels that behave like it

In `shallowest` order a split lists only the values its instances showed, so a value it
never saw is predicted `unknown` (tree_search, docs/deviations.md). Often other trees of
the same model do have evidence about that value: a walk that never tried `left` into a
rock still saw `up`, `down` and `right` into one, and in every split where rock was seen
it went the same way as tree and water. alike_fill/2 uses that evidence, and only that:

  - for every split on a cell in any tree of the model, and every value V it lists, the
    values W it lists with the very same subtree as V are V's companions there;
  - Alike(V) is the intersection of V's companions over every split that lists V and at
    least one other value (so one split where V and W go different ways is enough to
    part them);
  - a split that never saw V, but saw some of Alike(V), all with the same subtree, gets
    the branch V with that subtree;
  - failing that (Alike(V) empty, or its members listed there go different ways), V's
    *colour siblings* decide: the labels the split lists that read as V's type and state
    with another colour (label_features: `key_red` for `key_blue`, `door_red_closed` for
    `door_blue_closed`), each subtree read in V's colour (every label of the sibling's
    colour in it recoloured: `class(key_red)` is `class(key_blue)` for `key_blue`); if
    there are some and more than half of them read the same, V gets that subtree.
    Otherwise V stays unknown there.

With the order `colour_first` (option `colour_first(true)` of the learner, ours; the default
is the order above, `alike_first`) the colour siblings decide first and Alike(V) only
where they do not, and a sibling's evidence is read where the colour swap puts it. The
colour rule says a law read with two colours swapped is a law; swapping V's colour CV
with a sibling's CW everywhere, V's branch at the split reached by the path P (the values
the splits above took) is W's branch at the path P' (P with CV and CW swapped) read back
in CV. Where P names neither colour, P' is P: W's branch in the same split, as above.
Where it names one ("carrying key_grey" above the split), P' is another branch: the grey
door's toggle law under "carrying key_grey" (it opens) is no evidence for the yellow door
there, and the blue box's law under "carrying key_blue" is the grey box's under
"carrying key_grey". A P' the tree does not have (no branch, or another test at some
node) gives no evidence; the subtrees are read from the tree as searched. Alike(V) is
evidence that V and its companions went one way wherever both were seen, but often few
splits list V: a yellow closed door walked into (it blocks, as a locked door does) is
alike the grey locked door, so under "carrying nothing" it took the locked door's
`toggle` branch (it stays) where its sibling, the grey closed door, opens. MiniGrid's
laws are one law for every colour, so there the siblings are the stronger evidence
(UnlockPickup seed 7300 predicted a blue box to stay under `toggle` after grey ones had
vanished: docs/minigrid.md).

The colour rule is a prior, not evidence: an object's colour names *which* object, not
how it behaves (MiniGrid's laws are one law for every colour, but for a locked door's key,
which must match it). It is what lets a model that picked up red and green keys, but
never a blue one, predict `carrying` after picking up a blue key (a mission learned for
some colours carried to an unseen one: docs/minigrid.md#missions). Labels without a
colour feature (every label of the paper's tasks: no `_` in them) have no siblings, so
there the fill is the evidence's alone. The values filled are those some split of the
model lists.

The search marks the leaves it guarded (guard(Leaf, Tests), tree_search): their
Tests are not splits of the data, so they are neither evidence nor filled; unguard/2
makes them plain splits once the fill is done.

A filled branch is consistent with every instance (no instance reaches it) and never
replaces a branch the data made.
*/

%!  alike_fill(+Pairs:list, -Filled:list) is det.
%
%   Pairs are Cell-Tree pairs of one model (`shallowest` trees); Filled the same trees
%   with the branches Alike gives to values their splits never saw.
alike_fill(Pairs, Filled) :-
    alike_fill(Pairs, alike_first, Filled).

%!  alike_fill(+Pairs:list, +Order:atom, -Filled:list) is det.
%
%   alike_fill/2 in Order: `alike_first` (alike_fill/2's) or `colour_first` (the module
%   header).
alike_fill(Pairs, Order, Filled) :-
    must_be(oneof([alike_first, colour_first]), Order),
    alike_fill(Pairs, Order, guarded, Filled).

%!  alike_fill_unguarded(+Pairs:list, -Filled:list) is det.
%
%   alike_fill/2, then unguard/2 on every tree: the model's trees (tree.pl).
alike_fill_unguarded(Pairs, Filled) :-
    alike_fill_unguarded(Pairs, alike_first, Filled).

%!  alike_fill_unguarded(+Pairs:list, +Order:atom, -Filled:list) is det.
%
%   alike_fill/3, then unguard/2 on every tree.
alike_fill_unguarded(Pairs, Order, Filled) :-
    must_be(oneof([alike_first, colour_first]), Order),
    alike_fill(Pairs, Order, unguarded, Filled).

%   The evidence is read from each tree's form (copy_form/3) once per form: it is the
%   same for trees of one form (their subtrees are identical where the tree's are) and
%   a set (Alike(V) an intersection), so a view's cells that follow one law give it once.
alike_fill(Pairs, Order, Guards, Filled) :-
    maplist(tree_form, Pairs, Formed),
    findall(K-T, member(_-form(K, T, _), Formed), KTs0),
    sort(1, @<, KTs0, KTs),
    maplist(form_evidence, KTs, Evidence),
    findall(V-Same, ( member(e(VSames, _), Evidence), member(V-Same, VSames) ), VS0),
    keysort(VS0, VS),
    group_pairs_by_key(VS, Groups),
    maplist(alike_of, Groups, Alike0),
    list_to_assoc(Alike0, AlikeOf),
    findall(V, ( member(e(_, Vs1), Evidence), member(V, Vs1) ), Vs0),
    sort(Vs0, Vs),
    convlist(fillable(AlikeOf), Vs, Alike),
    variant_sha1(Order-Alike, AlikeKey),
    maplist(fill_pair(AlikeKey, Order-Alike, Guards), Formed, Filled).

%   tree_form(+Cell-Tree, -Cell-form(Key, Tree, Cells)): the hash of Tree's form
%   (copy_form/3) and the cells its copies name, kept by the tree's own hash (a model's
%   trees mostly come again, the same, at its next fill; a hash, not the tree, is kept:
%   a view's trees are large)
tree_form(Cell-T, Cell-form(Key, T, Cells)) :-
    variant_sha1(T, H),
    (   alike_tree_form(H, Key0, Cells0)
    ->  Key = Key0, Cells = Cells0
    ;   copy_form(T, Form, Cells),
        variant_sha1(Form, Key),
        assertz(alike_tree_form(H, Key, Cells)),
        alike_memo_bound(Cells)
    ).

%   form_evidence(+Key-Tree, -e(VSames, Values)): what the form Key (that of Tree) tells
%   the fill: its V-Same pairs (split_same/3) and the values its splits on a cell list
form_evidence(Key-T, Evidence) :-
    (   alike_form_evidence(Key, Evidence0)
    ->  Evidence = Evidence0
    ;   copy_form(T, Form, _),
        findall(V-Same, split_same(Form, V, Same), VSames),
        findall(V, ( sub_split(Form, split(cell(_), Bs, none)), member(V-_, Bs) ), Vs),
        Evidence = e(VSames, Vs),
        assertz(alike_form_evidence(Key, Evidence)),
        alike_memo_bound(Evidence)
    ).

%   every value some split lists that something can fill: with its Alike set, or with
%   [] where it has no companion but a colour, for the colour rule; a value with neither
%   is left out (a lookup per value: a split with many values is no quadratic work)
fillable(AlikeOf, V, V-A) :-
    (   get_assoc(V, AlikeOf, A0) -> A = A0 ; A = [] ),
    (   A \== [] -> true ; label_feature(V, colour, _) ).

alike_of(V-[S|Ss], V-A) :-
    foldl([X, A0, A1]>>ord_intersection(A0, X, A1), Ss, S, A).

%   split_same(+T, -V, -Same): a value V of a split on a cell of T (no `other`) and the
%   sorted values with the very same subtree. The values are grouped by subtree (a
%   sort), not compared pairwise: a split with many values is no quadratic work. Within
%   a split the values come in subtree order, which changes nothing: alike_fill/2
%   keysorts them, and each value comes once from a split.
split_same(T, V, Same) :-
    sub_split(T, split(cell(_), Bs, none)),
    Bs = [_, _|_],
    transpose_pairs(Bs, SubVs),
    group_pairs_by_key(SubVs, Groups),
    member(_-Vs, Groups),
    sort(Vs, Group),
    member(V, Vs),
    ord_del_element(Group, V, Same).

sub_split(T, T) :-
    T = split(_, _, _).
sub_split(split(_, Bs, O), S) :-
    (   member(_-Sub, Bs) ; O \== none, Sub = O ),
    sub_split(Sub, S).

%   fill_pair(+AlikeKey, +Alike, +Cell-Tree0, -Cell-Tree): Tree0 filled, from the memo
%   where a tree of the same form was filled with the same Alike. The form is the tree
%   with the cells its leaves copy numbered in order of first appearance (copy_form/3):
%   the fill compares subtrees only for identity (==) and takes a majority of them, so
%   it does the same to trees that differ only in which cells their leaves copy, and
%   the cells of a view that follow one law (each copying its own neighbour) are filled
%   once. (Ground numbers, not variables: the fill collects subtrees with findall/3,
%   which would make each variable a new one.)
fill_pair(AlikeKey, Order-Alike, Guards, Cell-form(FormKey, T0, Cells), Cell-T) :-
    (   alike_memo(AlikeKey, Guards, FormKey, FormOut)
    ->  true
    ;   copy_form(T0, Form, _),
        root_values(Order, Form, Vs),
        fill(Form, Order-Alike, root(Form, Vs)-[], Filled),
        (   Guards == guarded -> FormOut = Filled ; unguard(Filled, FormOut) ),
        assertz(alike_memo(AlikeKey, Guards, FormKey, FormOut)),
        alike_memo_bound(FormOut)
    ),
    (   Cells == [] -> T = FormOut ; Map =.. [m|Cells], form_copies(FormOut, Map, T) ).

:- dynamic
    alike_memo/4,                       % AlikeKey, guarded|unguarded, FormKey, FilledForm
    alike_tree_form/3,                  % TreeHash, FormKey, Cells (tree_form/2)
    alike_form_evidence/2.              % FormKey, e(VSames, Values) (form_evidence/2)

%   the memo's bound: past this many cells of terms kept (term_size/2, 8 bytes each:
%   some 32 MB) it is forgotten (only time is lost)
alike_memo_limit(4000000).

%   alike_memo_bound(+Kept): Kept was added to the memo
alike_memo_bound(Kept) :-
    alike_memo_limit(Max),
    term_size(Kept, Size0),
    Size is Size0 + 10,                 % and the clause's own
    flag(tree_alike_memo, N, N + Size),
    (   N + Size > Max
    ->  retractall(alike_memo(_, _, _, _)),
        retractall(alike_tree_form(_, _, _)),
        retractall(alike_form_evidence(_, _)),
        flag(tree_alike_memo, _, 0)
    ;   true
    ).

%   root_values(+Order, +Tree, -Values): the values Tree's splits list, which the order
%   colour_first reads its colour siblings from (alike_first reads none)
root_values(alike_first, _, []).
root_values(colour_first, T, Vs) :-
    findall(V, ( sub_split(T, split(_, Bs, _)), member(V-_, Bs) ), Vs0),
    sort(Vs0, Vs).

%   copy_form(+Tree, -Form, -Cells): Tree with every leaf copy(J) (guards' included)
%   copy('$copy'(K)), J the K-th of Cells (in order of first appearance)
copy_form(T0, T, Cells) :-
    copy_form(T0, T, 0-[], _-Rev),
    reverse(Rev, Cells).

copy_form(leaf(L0), leaf(L), S0, S) :-
    copy_label(L0, L, S0, S).
copy_form(guard(L0, G0), guard(L, G), S0, S) :-
    copy_label(L0, L, S0, S1),
    copy_form(G0, G, S1, S).
copy_form(split(A, Bs0, O0), split(A, Bs, O), S0, S) :-
    foldl(copy_form_branch, Bs0, Bs, S0, S1),
    (   O0 == none -> O = none, S = S1 ; copy_form(O0, O, S1, S) ).

copy_form_branch(V-S0, V-S, M0, M) :-
    copy_form(S0, S, M0, M).

copy_label(copy(J), copy('$copy'(K)), N0-Js0, S) :- !,
    (   nth1(K0, Js0, J)                % Js0 newest first
    ->  K is N0 - K0 + 1, S = N0-Js0
    ;   K is N0 + 1, S = K-[J|Js0]
    ).
copy_label(L, L, S, S).

%   form_copies(+Form, +Map, -Tree): copy_form/3 undone, Map m(J1, ...) the cells
form_copies(leaf(L0), Map, leaf(L)) :-
    form_label(L0, Map, L).
form_copies(guard(L0, G0), Map, guard(L, G)) :-
    form_label(L0, Map, L),
    form_copies(G0, Map, G).
form_copies(split(A, Bs0, O0), Map, split(A, Bs, O)) :-
    maplist(form_copies_branch(Map), Bs0, Bs),
    (   O0 == none -> O = none ; form_copies(O0, Map, O) ).

form_copies_branch(Map, V-S0, V-S) :-
    form_copies(S0, Map, S).

form_label(copy('$copy'(K)), Map, copy(J)) :- !,
    arg(K, Map, J).
form_label(L, _, L).

%   fill(+Tree0, +Order-Alike, +Root-Steps, -Tree): Tree0 with the branches the fill
%   gives; Root is root(Tree, Values), the whole tree as searched and the values its
%   splits list, and Steps the way from it to Tree0, newest first, Attr-Value (Value
%   '$other' for an `other` branch): what the order `colour_first` reads a sibling's
%   evidence by
fill(leaf(L), _, _, leaf(L)).
fill(guard(L, G), _, _, guard(L, G)).
fill(split(Attr, Bs0, O0), OA, Root-Steps, split(Attr, Bs, O)) :-
    maplist(fill_branch(OA, Attr, Root-Steps), Bs0, Bs1),
    (   O0 == none -> O = none ; fill(O0, OA, Root-[Attr-'$other'|Steps], O) ),
    (   Attr = cell(_), O == none
    ->  OA = Order-Alike,
        list_to_assoc(Bs1, Listed),     % a lookup per value, not a scan of Bs1
        findall(V-Sub,
                ( member(V-A, Alike),
                  \+ get_assoc(V, Listed, _),
                  unseen_branch(Order, V, A, Listed, Bs1, Root-Steps, Attr, Sub) ),
                New),
        append(Bs1, New, Bs2),
        keysort(Bs2, Bs)
    ;   Bs = Bs1
    ).

%   unseen_branch(+Order, +V, +AlikeV, +Listed, +Bs, +Root-Steps, +Attr, -Sub) is
%   semidet: the branch the fill gives V, never seen by the split on Attr with branches
%   Bs (Listed as an assoc) that Steps lead to from Root
unseen_branch(alike_first, V, A, Listed, Bs, _, _, Sub) :-
    (   alike_branch(A, Listed, Sub)
    ->  true
    ;   colour_branch(V, Bs, Sub)
    ).
unseen_branch(colour_first, V, A, Listed, _, Root-Steps, Attr, Sub) :-
    (   swapped_colour_branch(V, Root, Steps, Attr, Sub)
    ->  true
    ;   alike_branch(A, Listed, Sub)
    ).

%!  unguard(+Tree, -ContractTree) is det.
%
%   Tree with every guard(Leaf, Tests) of the search (tree_search:guarded_leaf/4)
%   replaced by its Tests: the tree terms of tree.pl's header. A test on a cell the path
%   to the guard already tested is left out (its branch is the one the path took).
unguard(T0, T) :-
    unguard(T0, [], T).

unguard(leaf(L), _, leaf(L)).
unguard(guard(_, G0), Known, G) :-
    unguard(G0, Known, G).
unguard(split(A, Bs0, O0), Known, T) :-
    (   A = cell(J), memberchk(J-V, Known), memberchk(V-Sub, Bs0)
    ->  unguard(Sub, Known, T)
    ;   maplist(unguard_branch(A, Known), Bs0, Bs),
        (   O0 == none -> O = none ; unguard(O0, Known, O) ),
        T = split(A, Bs, O)
    ).

unguard_branch(A, Known, V-S0, V-S) :-
    (   A = cell(J) -> Known1 = [J-V|Known] ; Known1 = Known ),
    unguard(S0, Known1, S).

fill_branch(OA, Attr, Root-Steps, V-S0, V-S) :-
    fill(S0, OA, Root-[Attr-V|Steps], S).

%   the one subtree of every listed value in A (Listed: the split's branches as an
%   assoc), if at least one is listed
alike_branch(A, Listed, Sub) :-
    findall(S, ( member(W, A), get_assoc(W, Listed, S) ), [Sub|Subs]),
    maplist(==(Sub), Subs).

%   the subtree of most colour siblings of V listed in Bs, each read in V's colour
%   (recoloured/4): the one more than half of them read alike, if there is one (one
%   sibling whose data made an odd subtree, a proxy test for a label seen once, does
%   not leave V unknown where the others agree; two that disagree, or a tie, do)
colour_branch(V, Bs, Sub) :-
    label_feature(V, colour, CV),
    findall(S, ( member(W-SW, Bs), colour_sibling(V, W),
                 label_feature(W, colour, CW), recoloured(SW, CW, CV, S) ), Subs),
    majority(Subs, Sub).

majority(Subs, Sub) :-
    length(Subs, N),
    N > 0,
    msort(Subs, Sorted),
    clumped(Sorted, Counts),
    member(Sub-K, Counts),
    2*K > N,
    !.

%   swapped_colour_branch(+V, +Root, +Steps, +Attr, -Sub) is semidet: the order
%   `colour_first`'s reading of V's colour siblings (the module header): for each colour
%   CW of a sibling some split of the tree lists, the branch of V's label in CW at the
%   way with CV and CW swapped, read back in V's colour CV; the one more than half of
%   those found read alike
swapped_colour_branch(V, root(Tree, Values), Steps, Attr, Sub) :-
    label_feature(V, colour, CV),
    reverse(Steps, Way),
    findall(CW, ( member(W, Values), colour_sibling(V, W), label_feature(W, colour, CW) ),
            Cs0),
    sort(Cs0, Cs),
    findall(S, ( member(CW, Cs),
                 with_colour(V, CV, CW, W),
                 maplist(swapped_step(CV, CW), Way, Way1),
                 way_split(Way1, Tree, Attr, Bs1),
                 memberchk(W-SW, Bs1),
                 recoloured(SW, CW, CV, S) ),
            Subs),
    majority(Subs, Sub).

%   a step of the way with C1 and C2 swapped: in a label, or the colour word itself (a
%   mission's slot)
swapped_step(C1, C2, A-V0, A-V) :-
    (   V0 == '$other' -> V = V0
    ;   V0 == C1 -> V = C2
    ;   V0 == C2 -> V = C1
    ;   recoloured_label(V0, C1, C2, V)
    ).

%   way_split(+Way, +Tree, +Attr, -Bs) is semidet: the branches of the split on Attr that
%   Way (Attr-Value steps from the root) leads to in Tree, each node on the way a split
%   on its step's attribute
way_split([], split(Attr, Bs, _), Attr, Bs).
way_split([A-V|Way], split(A, Bs, O), Attr, BsF) :-
    (   V == '$other'
    ->  O \== none, way_split(Way, O, Attr, BsF)
    ;   memberchk(V-T, Bs), way_split(Way, T, Attr, BsF)
    ).

%   W reads as V's type and state (both or neither with a state), another colour
colour_sibling(V, W) :-
    W \== V,
    label_feature(V, colour, CV),
    label_feature(W, colour, CW),
    CV \== CW,
    label_feature(V, type, T),
    label_feature(W, type, T),
    (   label_feature(V, state, S)
    ->  label_feature(W, state, S)
    ;   \+ label_feature(W, state, _)
    ).

%   recoloured(+Tree, +From, +To, -Tree1): Tree with the colours From and To swapped in
%   its leaves and its splits' values (key_red's pick-up law `class(key_red)` read for
%   key_blue is `class(key_blue)`; door_red_locked's toggle law, open when carrying
%   key_red, is for door_blue_locked open when carrying key_blue). A swap, not a
%   one-way change: a subtree that tells From from To (what was carried before, key_red
%   or key_blue) keeps the two apart, where a one-way change made two branches of one
%   value.
recoloured(leaf(L0), From, To, leaf(L)) :-
    recoloured_leaf(L0, From, To, L).
recoloured(guard(L0, G0), From, To, guard(L, G)) :-
    recoloured_leaf(L0, From, To, L),
    recoloured(G0, From, To, G).
recoloured(split(A, Bs0, O0), From, To, split(A, Bs, O)) :-
    maplist(recoloured_branch(From, To), Bs0, Bs1),
    keysort(Bs1, Bs),
    (   O0 == none -> O = none ; recoloured(O0, From, To, O) ).

recoloured_branch(From, To, V0-S0, V-S) :-
    recoloured_label(V0, From, To, V),
    recoloured(S0, From, To, S).

recoloured_leaf(class(L0), From, To, class(L)) :- !,
    recoloured_label(L0, From, To, L).
recoloured_leaf(L, _, _, L).

recoloured_label(L0, From, To, L) :-
    (   label_feature(L0, colour, From)
    ->  with_colour(L0, From, To, L)
    ;   label_feature(L0, colour, To)
    ->  with_colour(L0, To, From, L)
    ;   L = L0
    ).

with_colour(L0, C0, C, L) :-
    atomic_list_concat(Parts, '_', L0),
    Parts = [T, C0|Rest],
    atomic_list_concat([T, C|Rest], '_', L).
