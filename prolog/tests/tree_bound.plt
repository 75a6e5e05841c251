:- use_module('../experience').
:- use_module('../learner/tree').
:- use_module('../learner/tree_index').
:- use_module('../learner/tree_node').
:- use_module('../learner/tree_search').
:- use_module('../learner/tree_bound').
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(random)).
:- use_module(library(yall)).

%   tree_bound: the lower bound on a cell's tree depth used by --max-depth auto
%   (tree_search:auto_cell/3), checked against the search at each fixed depth, which
%   does not use it

bits(N, Bs) :- length(Bs, N), maplist([B]>>member(B, ['0', '1']), Bs).

and3(['1', '1', '1'], '1') :- !.
and3(_, '0').

xor('0', '0', '0').  xor('0', '1', '1').  xor('1', '0', '1').  xor('1', '1', '0').

%   all 8 states of a, b, c: a' = a & b & c, b' = b xor c, c' = a xor b xor c
store_abc(M) :-
    clear_experience(M), clear_model(M),
    forall(bits(3, [A, B, C]),
           ( and3([A, B, C], A1), xor(B, C, B1), xor(A, B, AB), xor(AB, C, C1),
             add_transition(M, [A, B, C], step, [A1, B1, C1], _) )).

cell_bound(M, Cell, L) :-
    model_index(M, Ix),
    new_counter(St),
    cell_ctx(Ix, none, Cell, 0, St, paper, 3, Ctx),
    depth_bound(Ix, Ctx, L, _).

%   learn_model/2 from no memo (clear_model/1 keeps the experience), its stats and trees
fresh_learn(M, Opts, Stats, Trees) :-
    clear_model(M),
    learn_model(M, Opts),
    model_stats(M, Stats),
    findall(C-T, model_tree(M, C, T), Trees).

%   the smallest MaxDepth at which the search (at that depth, no bound) gives Cell a
%   tree, and that tree
smallest_depth(M, Opts, Cell, D, T) :-
    between(0, 12, D),
    learn_model(M, [max_depth(D)|Opts]),
    model_tree(M, Cell, T),
    !.

:- begin_tests(tree_bound).

%   a' = a & b & c: at 1,1,1 each variable alone changes a', and a copy of c after
%   testing a and b reads the third: bound 2, its depth. b' = b xor c: at b = c = 1 both
%   change it and neither is a copy of it (b' = 0): bound 2, its depth. Parity: every
%   state has three such neighbours, and some variable equal to its class: bound 2,
%   where its smallest tree has depth 3 (the bound is not always the depth)
test(bound_values, [cleanup((clear_experience(t_bd), clear_model(t_bd)))]) :-
    store_abc(t_bd),
    maplist(cell_bound(t_bd), [1, 2, 3], Ls),
    Ls == [2, 2, 2],
    smallest_depth(t_bd, [], 1, 2, _),
    smallest_depth(t_bd, [], 2, 2, _),
    smallest_depth(t_bd, [], 3, 3, _).

%   at the bound auto finds its tree with no failing search: the search at every
%   attribute (MaxDepth 6, the bound of auto) and nothing else, where the only cell of a
%   depth of 4 or more has its depth as its bound (a' = a & b & c & d & e: bound 4,
%   after testing four variables a copy of the fifth; b to e keep their values). (A
%   cell whose tree at every attribute has depth 3 is deepened 1, 2 with no bound made:
%   tree_search:auto_search/3.)
test(auto_at_the_bound_runs_no_failing_search,
     [cleanup((clear_experience(t_bd2), clear_model(t_bd2)))]) :-
    clear_experience(t_bd2), clear_model(t_bd2),
    forall(bits(5, [A, B, C, D, E]),
           ( and_all([A, B, C, D, E], A1),
             add_transition(t_bd2, [A, B, C, D, E], step, [A1, B, C, D, E], _) )),
    cell_bound(t_bd2, 1, 4),
    fresh_learn(t_bd2, [max_depth(6)], S6, T6),
    fresh_learn(t_bd2, [max_depth(auto)], SA, TA),
    TA == T6,
    smallest_depth(t_bd2, [], 1, 4, T1),
    memberchk(1-T1, TA),
    SA.nodes =:= S6.nodes.

and_all(Vs, '1') :- maplist(==('1'), Vs), !.
and_all(_, '0').

%   on random networks (all states or a part of them, one action or two), every cell's
%   bound is at most its smallest depth, and auto's tree is the search's at that depth
%   (in the shallowest order too: it deepens by itself)
test(bound_is_sound_and_auto_unchanged,
     [forall(between(1, 40, Seed)),
      cleanup((clear_experience(t_bd3), clear_model(t_bd3)))]) :-
    set_random(seed(Seed)),
    random_between(3, 6, N),
    random_member(Actions, [[step], [step, hold]]),
    random_member(Part, [all, some]),
    findall(Cell-F, ( between(1, N, Cell), random_function(N, F) ), Fs),
    clear_experience(t_bd3), clear_model(t_bd3),
    forall(( bits(N, P), member(A, Actions),
             ( Part == all -> true ; random(X), X < 0.6 ) ),
           ( maplist(next_value(P, A), Fs, Next),
             add_transition(t_bd3, P, A, Next, _) )),
    random_member(Search, [paper, shallowest]),
    Opts = [search(Search)],
    learn_model(t_bd3, [max_depth(auto)|Opts]),
    forall(between(1, N, Cell),
           ( cell_bound(t_bd3, Cell, L),
             learn_model(t_bd3, [max_depth(auto)|Opts]),
             model_tree(t_bd3, Cell, TA),
             smallest_depth(t_bd3, Opts, Cell, D, TD),
             assertion(L =< D),
             assertion(TA == TD) )).

%   with a node budget, auto keeps the tree it found when the budget runs out before
%   the depth is proved the smallest (status unproven): the tree is consistent with
%   every stored instance and at least as deep as the smallest; with no budget no
%   cell is unproven. Over these networks and budgets some cell is unproven (else the
%   test would check nothing).
test(auto_budget_keeps_the_tree_found,
     [cleanup((clear_experience(t_bd6), clear_model(t_bd6)))]) :-
    findall(x,
            ( between(1, 30, Seed),
              set_random(seed(Seed)),
              random_between(4, 6, N),
              findall(Cell-F, ( between(1, N, Cell), random_function(N, F) ), Fs),
              clear_experience(t_bd6), clear_model(t_bd6),
              forall(bits(N, P),
                     ( maplist(next_value(P, step), Fs, Next),
                       add_transition(t_bd6, P, step, Next, _) )),
              fresh_learn(t_bd6, [max_depth(auto), search(shallowest)], S0, Smallest),
              assertion(S0.unproven == []),
              between(2, 12, B),
              fresh_learn(t_bd6, [max_depth(auto), search(shallowest), node_budget(B)],
                          _, Trees),
              tree:cell_status(t_bd6, Cell, unproven(_)),
              memberchk(Cell-T, Trees),
              memberchk(Cell-T0, Smallest),
              searched_depth(T, D), searched_depth(T0, D0),
              assertion(D >= D0),
              assertion(consistent(t_bd6, Cell)) ),
            Unproven),
    Unproven \== [].

%   a budget that runs out gives the greedy tree (tree_search:out_of_budget/3) where
%   the search has none or a deeper one. a' = c & d | e & f on all 64 states: no split
%   of them has a leaf child, so every utility is 0 and the search at the bound takes
%   the attributes in index order (a, then b, irrelevant: a tree of depth 5 after 16
%   nodes); the greedy tree takes the splits that leave the least impurity, and gives a
%   tree of the smallest depth, 3. With 6 nodes the search ran out with no tree
%   (exhausted), with 25 after the depth-5 tree; both now keep a depth-3 tree, unproven
%   and consistent with every instance.
test(auto_budget_out_gives_the_greedy_tree,
     [forall(( member(Search, [paper, shallowest]), member(B, [6, 25]) )),
      cleanup((clear_experience(t_bd7), clear_model(t_bd7)))]) :-
    clear_experience(t_bd7), clear_model(t_bd7),
    forall(bits(6, P),
           ( P = [_, _, C, D, E, F],
             ( ( C-D == '1'-'1' ; E-F == '1'-'1' ) -> V = '1' ; V = '0' ),
             add_transition(t_bd7, P, step, [V, '0', '0', '0', '0', '0'], _) )),
    fresh_learn(t_bd7, [max_depth(auto), search(Search)], S0, Smallest),
    assertion(S0.unproven == []),
    memberchk(1-T0, Smallest),
    searched_depth(T0, D0),
    assertion(D0 =:= 3),
    fresh_learn(t_bd7, [max_depth(auto), search(Search), node_budget(B)], S, Trees),
    assertion(S.unproven == [1]),
    assertion(S.exhausted == []),
    memberchk(1-T, Trees),
    searched_depth(T, D),
    assertion(D =:= D0),
    assertion(consistent(t_bd7, 1)).

%   every stored instance's next value at Cell is what Cell's tree predicts
consistent(M, Cell) :-
    forall(experience_instance(M, _, PT, A, NT),
           ( PT =.. [_|P],
             predict_percept(M, P, A, Pred),
             nth1(Cell, Pred, V), arg(Cell, NT, V) )).

random_function(N, f(Ins, Table)) :-
    random_between(0, 4, K0), K is min(K0, N),
    numlist(1, N, All), random_permutation(All, Perm),
    length(Ins, K), append(Ins, _, Perm),
    findall(V, ( bits(K, _), random_member(V, ['0', '1']) ), Vs),
    Table =.. [t|Vs].

next_value(P, A, _-f(Ins, Table), V) :-
    (   A == hold
    ->  (   Ins = [J|_] -> nth1(J, P, V) ; V = '0' )
    ;   foldl(input_bit(P), Ins, 0, I),
        I1 is I + 1,
        arg(I1, Table, V)
    ).

%   (a helper, not a yall lambda: a lambda's free P is copied unbound, and every
%   function read its table's first entry)
input_bit(P, J, I0, I) :-
    nth1(J, P, B),
    (   B == '1' -> I is 2 * I0 + 1 ; I is 2 * I0 ).

%   the groups of neighbours are those of a comparison of every pair, packed percepts
%   (up to 15 labels) or not (more), with the action
test(neighbour_groups_are_every_pair_at_one_attribute,
     [forall(member(Labels-Seed, [[p, q, r]-1, [p, q, r]-2, many-3])),
      cleanup((clear_experience(t_bd4), clear_model(t_bd4)))]) :-
    set_random(seed(Seed)),
    (   Labels == many
    ->  numlist(1, 20, Ns), maplist(label_n, Ns, Ls)
    ;   Ls = Labels
    ),
    clear_experience(t_bd4), clear_model(t_bd4),
    length(Base, 4), maplist(random_label(Ls), Base),
    forall(between(1, 150, _),
           ( maplist(mutated(Ls), Base, P),
             random_member(A, [up, down]),
             catch(add_transition(t_bd4, P, A, P, _), error(lead1_contradiction(_, _, _, _), _),
                   true) )),
    model_index(t_bd4, Ix),
    neighbour_groups(Ix, Groups),
    ix_count(Ix, Count), ix_instances(Ix, IMs),
    findall(J-X-Y,
            ( between(1, Count, X), between(1, Count, Y), X < Y,
              arg(X, IMs, im(AX, _, PX)), arg(Y, IMs, im(AY, _, PY)),
              PX =.. [_|VX], PY =.. [_|VY], append(VX, [AX], WX), append(VY, [AY], WY),
              findall(K, ( nth1(K, WX, U), nth1(K, WY, W), U \== W ), [J]) ),
            Pairs),
    Pairs \== [],
    findall(J-X-Y,
            ( member(J-IdVs, Groups), member(X-_, IdVs), member(Y-_, IdVs), X < Y ),
            Grouped0),
    msort(Pairs, P1), msort(Grouped0, G1),
    P1 == G1.

%   a sparse instance set, as states sampled from many variables are: no two instances
%   differ at one attribute alone, so sensitivity bounds nothing (0); a' = a & b & c is 1
%   at x = 111000 alone, and its three instances of class 0 differ from it at {a, d},
%   {b, e} and {c, f}: x's path meets each of these disjoint sets (or its leaf copies
%   one of a, b, c, where x holds its class): the hitting-set bound is 2, the smallest
%   depth (no single test leaves x with instances of class 0 that one cell copies)
test(hitting_bound_on_a_sparse_set,
     [cleanup((clear_experience(t_bd5), clear_model(t_bd5)))]) :-
    clear_experience(t_bd5), clear_model(t_bd5),
    forall(member(P, [['1','1','1','0','0','0'], ['0','1','1','1','0','0'],
                      ['1','0','1','0','1','0'], ['1','1','0','0','0','1']]),
           ( P = [A, B, C|Rest], and3([A, B, C], A1),
             add_transition(t_bd5, P, step, [A1, B, C|Rest], _) )),
    cell_bound(t_bd5, 1, 0),
    cell_hitting_bound(t_bd5, 1, 6, 2),
    smallest_depth(t_bd5, [], 1, 2, _),
    fresh_learn(t_bd5, [max_depth(auto)], _, TA),
    smallest_depth(t_bd5, [], 1, 2, T2),
    memberchk(1-T2, TA).

%   the hitting-set bound on random networks from a part of their states: every cell's
%   bound is at most its smallest depth (auto's trees, which it prunes, are checked
%   against the search at that depth by bound_is_sound_and_auto_unchanged above)
test(hitting_bound_is_sound,
     [forall(between(1, 40, Seed)),
      cleanup((clear_experience(t_bd6), clear_model(t_bd6)))]) :-
    set_random(seed(Seed)),
    random_between(4, 7, N),
    findall(Cell-F, ( between(1, N, Cell), random_function(N, F) ), Fs),
    clear_experience(t_bd6), clear_model(t_bd6),
    forall(( bits(N, P), ( maplist(==('0'), P) -> true ; random(X), X < 0.3 ) ),
           ( maplist(next_value(P, step), Fs, Next),
             add_transition(t_bd6, P, step, Next, _) )),
    random_member(Search, [paper, shallowest]),
    Opts = [search(Search)],
    forall(between(1, N, Cell),
           ( Cap is N + 1,
             cell_hitting_bound(t_bd6, Cell, Cap, L),
             smallest_depth(t_bd6, Opts, Cell, D, _),
             assertion(L =< D) )).

%   a family's sets are the same made from the packed percepts (attributes as nibbles,
%   the form of every index with at most 15 labels) as cell by cell (the form of one
%   with more): for every instance x of every cell of random networks, against the
%   instances of the other classes
test(hitting_families_alike_in_either_form,
     [forall(between(1, 20, Seed)),
      cleanup((clear_experience(t_bd7), clear_model(t_bd7)))]) :-
    set_random(seed(Seed)),
    random_between(3, 7, N),
    findall(Cell-F, ( between(1, N, Cell), random_function(N, F) ), Fs),
    clear_experience(t_bd7), clear_model(t_bd7),
    forall(( bits(N, P), random(X), X < 0.6 ),
           ( maplist(next_value(P, step), Fs, Next),
             add_transition(t_bd7, P, step, Next, _) )),
    model_index(t_bd7, Ix),
    ix_count(Ix, Count),
    All is (1 << (Count + 1)) - 2,
    forall(( between(1, N, Cell),
             new_counter(St),
             cell_ctx(Ix, none, Cell, 0, St, paper, 3, Ctx),
             ctx_classes(Ctx, Classes),
             Classes = [_, _|_],
             member(_-B, Classes),
             Others is All /\ \ B,
             between(1, Count, X),
             B /\ (1 << X) =\= 0 ),
           ( tree_bound:family_form(Ix, Others, Form),
             assertion(Form = nibbles(_, _)),
             Form = nibbles(_, DCx),
             tree_bound:hitting_family(Ix, Ctx, X, Others, Form, S1, C1),
             tree_bound:hitting_family(Ix, Ctx, X, Others, bits(DCx), S2, C2),
             assertion(S1-C1 == S2-C2),
             tree_bound:hitting_family(Ix, Ctx, X, Others, nibbles(none, DCx), S4, C4),
             assertion(S1-C1 == S4-C4),
             reference_family(Ix, X, Others, S3),
             assertion(S1 == S3) )).

%   a family as the module's header defines it, made the plain way (valid where every
%   other instance is among the nearest: fewer than near_count/1 of them): the sets of
%   attributes at which x differs from each other instance, cell by cell, in instance
%   order, stably sorted by size, those with a subset before them dropped
reference_family(Ix, X, Others, Sets) :-
    ix_ncells(Ix, NCells),
    ix_instances(Ix, IMs),
    arg(X, IMs, im(AX, _, PX)),
    findall(N-D,
            ( between(1, 1000, Y), Others /\ (1 << Y) =\= 0,
              arg(Y, IMs, im(AY, _, PY)),
              findall(J, ( between(1, NCells, J), arg(J, PX, V), \+ arg(J, PY, V) ), Js),
              ( AX == AY -> Js1 = Js ; NA is NCells + 1, append(Js, [NA], Js1) ),
              foldl([J, B0, B]>>(B is B0 \/ (1 << J)), Js1, 0, D),
              N is popcount(D) ),
            Sized),
    keysort(Sized, Sorted),
    foldl([_-D, K0, K]>>( member(S, K0), S /\ \ D =:= 0 -> K = K0 ; K = [D|K0] ),
          Sorted, [], Rev),
    reverse(Rev, Sets).

:- end_tests(tree_bound).

cell_hitting_bound(M, Cell, Cap, L) :-
    model_index(M, Ix),
    new_counter(St),
    cell_ctx(Ix, none, Cell, 0, St, paper, 3, Ctx),
    hitting_bound(Ix, Ctx, Cap, L, _).

label_n(I, L) :- atom_concat(l, I, L).
random_label(Ls, V) :- random_member(V, Ls).
mutated(Ls, V0, V) :- random(X), ( X < 0.3 -> random_member(V, Ls) ; V = V0 ).
