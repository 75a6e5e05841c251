:- use_module('../experience').
:- use_module('../learner/tree').
:- use_module(library(lists)).
:- use_module(library(random)).

%   Paper Fig. 6a: rows o1 o2 o3 o4 -> class o5
fig6([ [a, b, a, b]-c, [a, c, b, b]-c, [a, b, b, a]-c,
       [b, b, a, b]-b, [b, c, b, a]-c, [b, a, a, a]-a ]).

%   Paper Fig. 3: three instances of a 3x3 world, labels '-', a, b, c
fig3(M) :-
    clear_experience(M), clear_model(M),
    add_transition(M, ['-',a,'-',a,'-','-',c,b,'-'], right, [a,'-','-','-','-',a,b,'-',c], _),
    add_transition(M, [a,'-','-','-','-',a,b,'-',c], up, [b,'-',c,a,'-','-','-','-',a], _),
    add_transition(M, [b,'-',c,a,'-','-','-','-',a], up, [b,'-',c,a,'-','-','-','-',a], _).

cleanup(M) :- clear_experience(M), clear_model(M).

:- begin_tests(paper_figures).

test(fig6_utilities) :-
    fig6(Rows),
    rows_utilities(Rows, Ranking),
    pairs_keys(Ranking, Order),
    Order == [1, 2, 3, 4],                     % o1 > o2 > o3 > o4
    memberchk(1-U1, Ranking), U1 =:= 3,
    memberchk(3-U3, Ranking), U3 =:= 1r2,
    memberchk(4-U4, Ranking), U4 =:= 0.

%   The paper prints U(o2) = 2; formula (2) gives 1/2 (class c: K=1, N=1) + 0 (class b:
%   N=1) + 1 (class a: K=1) = 3/2. The ranking is the same either way.
test(fig6_u_o2_is_3_halves_where_the_paper_prints_2) :-
    fig6(Rows),
    rows_utilities(Rows, Ranking),
    memberchk(2-U2, Ranking),
    PaperU2 = 2,
    U2 =:= 3r2,
    U2 =\= PaperU2.

%   The counts a split state keeps of a candidate (tree_node:kid_candidate/7,
%   tree_reuse:gained_attr/7 brings a utility up to date from them): for every class
%   its leaves cover, K + P and N, whose K + P / (K + P + N) sum to U. Fig. 6's o2:
%   class a (bit 1) K = 1, N = 0; class c (bit 4) K = 1, N = 1; b, covered by no
%   leaf, not counted.
test(fig6_counts_sum_to_utility) :-
    fig6(Rows),
    tree_index:rows_index(Rows, Ix),
    tree_search:new_counter(St),
    tree_node:cell_ctx(Ix, none, 1, 0, St, paper, 2, Ctx),
    tree_index:ix_count(Ix, Count),
    tree_node:ctx_nattrs(Ctx, NAttrs),
    tree_node:ctx_classes(Ctx, Classes),
    All is (1 << (Count + 1)) - 2,
    tree_node:node_classes(Classes, All, 1, SC),
    tree_node:scratch_kids(1, NAttrs, All, SC, 0-0, Ctx, _, CL, LCL),
    forall(( nth1(J, CL, NU-cand(J, _, _)), nth1(J, LCL, lc(_, _, Counts)) ),
           ( foldl([_-KP-N, U0, U1]>>(U1 is U0 + KP rdiv (KP + N)), Counts, 0, U),
             assertion(U =:= -NU) )),
    nth1(2, LCL, lc(3, LC2, Counts2)),
    assertion(LC2 =:= 5),
    assertion(Counts2 == [1-1-0, 4-1-1]).

test(fig6_tree, [forall(member(S, [paper, shallowest, shallowest_plain]))]) :-
    fig6(Rows),
    rows_tree(Rows, [search(S)], T),
    T == split(cell(1), [a-leaf(class(c)), b-leaf(copy(2))], none).

test(fig3_f6_is_copy_o2, [cleanup(cleanup(t_fig3))]) :-
    fig3(t_fig3),
    learn_model(t_fig3, []),
    model_tree(t_fig3, 6, T),
    T == leaf(copy(2)).

test(fig3_f1_other_branch, [cleanup(cleanup(t_fig3))]) :-
    fig3(t_fig3),
    learn_model(t_fig3, []),
    model_tree(t_fig3, 1, T),
    T == split(cell(1), ['-'-leaf(class(a))], leaf(class(b))).

test(fig3_f1_predicts_unseen_value_by_other, [cleanup(cleanup(t_fig3))]) :-
    fig3(t_fig3),
    learn_model(t_fig3, []),
    predict_cell(t_fig3, 1, [c,'-','-','-','-','-','-','-','-'], up, V),
    V == b.

test(fig3_predicts_own_instances, [cleanup(cleanup(t_fig3))]) :-
    fig3(t_fig3),
    learn_model(t_fig3, []),
    predict_percept(t_fig3, ['-',a,'-',a,'-','-',c,b,'-'], right, N),
    N == [a,'-','-','-','-',a,b,'-',c].

:- end_tests(paper_figures).

:- begin_tests(build_tree).

test(pure_set_is_class_leaf) :-
    rows_tree([[a, b]-x, [b, a]-x], [], T),
    T == leaf(class(x)).

test(predictive_lowest_index) :-
    rows_tree([[a, a, b]-a, [b, b, b]-b], [], T),
    T == leaf(copy(1)).

test(no_tree_within_depth_zero) :-
    rows_tree([[a]-x, [b]-y], [max_depth(0)], T),
    T == none.

test(single_value_attribute_not_split) :-
    %   attribute 1 is constant: only attribute 2 separates
    rows_tree([[k, a]-x, [k, b]-y, [k, c]-y], [], T),
    T == split(cell(2), [a-leaf(class(x))], leaf(class(y))).

test(other_prefers_larger_group) :-
    %   values a,b -> x (two), c,d,e -> y (three): y's group becomes `other`
    rows_tree([[a]-x, [b]-x, [c]-y, [d]-y, [e]-y], [], T),
    T == split(cell(1), [a-leaf(class(x)), b-leaf(class(x))], leaf(class(y))).

test(other_equal_groups_more_instances_wins) :-
    rows_tree([[a, 1]-x, [b, 1]-x, [c, 1]-y, [d, 1]-y, [d, 2]-y], [], T),
    T == split(cell(1), [a-leaf(class(x)), b-leaf(class(x))], leaf(class(y))).

test(xor_needs_depth_two) :-
    Rows = [[a, a]-s, [a, b]-d, [b, a]-d, [b, b]-s],
    rows_tree(Rows, [max_depth(1)], none),
    rows_tree(Rows, [max_depth(2)], T),
    tree_depth(T, 2).

test(shallowest_is_not_deeper_than_paper, [forall(between(1, 15, Seed))]) :-
    random_rows(Seed, 5, 3, 14, Rows),
    rows_tree(Rows, [search(paper)], TP),
    rows_tree(Rows, [search(shallowest)], TS),
    (   TP == none
    ->  TS == none
    ;   tree_depth(TP, DP), tree_depth(TS, DS), DS =< DP
    ).

%   cell 2 keeps its label "s" in every instance: the paper labels that class(s), the
%   frame rule of `shallowest` copy(2); a set whose own label changes stays class(p)
test(frame_rule_copies_own_cell, [cleanup(cleanup(t_frame))]) :-
    cleanup(t_frame),
    add_transition(t_frame, [p, s], up, [p, s], _),
    add_transition(t_frame, [q, s], up, [p, s], _),
    learn_model(t_frame, [search(paper)]),
    model_tree(t_frame, 2, leaf(class(s))),
    learn_model(t_frame, [search(shallowest_plain)]),
    model_tree(t_frame, 2, leaf(class(s))),
    learn_model(t_frame, [search(shallowest)]),
    model_tree(t_frame, 2, leaf(copy(2))),
    model_tree(t_frame, 1, leaf(class(p))).

:- end_tests(build_tree).

%   random_rows(+Seed, +NAttrs, +NLabels, +NRows, -Rows): distinct value vectors, class
%   a random function of them
random_rows(Seed, NA, NL, NR, Rows) :-
    set_random(seed(Seed)),
    numlist(1, NL, Ls0), maplist([I, L]>>atom_concat(l, I, L), Ls0, Ls),
    length(Rows0, NR),
    maplist(random_row(NA, Ls), Rows0),
    sort(1, @<, Rows0, Rows).

random_row(NA, Ls, Vs-C) :-
    length(Vs, NA),
    maplist([V]>>random_member(V, Ls), Vs),
    (   random(X), X < 0.5
    ->  random_member(C, Ls)
    ;   random_between(1, NA, J), nth1(J, Vs, C)
    ).

%   random transitions: percepts over few labels, next cells copies or constants
random_model(M, Seed, NCells, NInst) :-
    cleanup(M),
    set_random(seed(Seed)),
    Ls = [p, q, r],
    numlist(1, NInst, Is),
    forall(member(_, Is),
           ( length(P, NCells), maplist([V]>>random_member(V, Ls), P),
             random_member(A, [up, down, left, right]),
             length(N, NCells),
             maplist(random_cell(P, A), N),
             catch(add_transition(M, P, A, N, _), error(lead1_contradiction(_, _, _, _), _),
                   true) )).

random_cell(P, A, V) :-
    random(X),
    (   X < 0.3 -> random_member(V, [p, q, r])
    ;   A == up -> nth1(1, P, V)
    ;   last(P, V)
    ).

:- begin_tests(consistency).

test(every_tree_fits_every_instance,
     [ forall((between(1, 6, Seed), member(S, [paper, shallowest, shallowest_plain]))),
       cleanup(cleanup(t_rand)) ]) :-
    random_model(t_rand, Seed, 5, 40),
    learn_model(t_rand, [search(S)]),
    model_consistent(t_rand, V),
    V == [],
    model_stats(t_rand, St),
    length(St.failed, NF),
    length(St.exhausted, NE),
    St.trees + NF + NE =:= 5.

test(update_keeps_consistency, [forall(member(S, [paper, shallowest])), cleanup(cleanup(t_upd))]) :-
    random_model(t_upd, 7, 5, 15),
    learn_model(t_upd, [search(S)]),
    random_model(t_src, 8, 5, 30),
    experience_triples(t_src, Ts),
    cleanup(t_src),
    forall(member([P, A, N], Ts),
           catch(update_model(t_upd, P, A, N, _), error(lead1_contradiction(_, _, _, _), _),
                 true)),
    model_consistent(t_upd, V),
    V == [].

test(update_rebuilds_only_mispredicting_trees, [cleanup(cleanup(t_fig3))]) :-
    fig3(t_fig3),
    experience_triples(t_fig3, [T0, T1, [P2, A2, N2]]),
    cleanup(t_fig3),
    forall(member([P, A, N], [T0, T1]), add_transition(t_fig3, P, A, N, _)),
    learn_model(t_fig3, []),
    findall(C, ( between(1, 9, C),
                 predict_cell(t_fig3, C, P2, A2, V), \+ nth1(C, N2, V) ), Wrong),
    update_model(t_fig3, P2, A2, N2, Rebuilt),
    Rebuilt == Wrong,
    model_stats(t_fig3, St),
    St.rebuilt == Wrong,
    predict_percept(t_fig3, P2, A2, Pred),
    Pred == N2,
    update_model(t_fig3, P2, A2, N2, Again),
    Again == [].

test(update_same_tree_as_full_rebuild_for_rebuilt_cells,
     [forall(member(S, [paper, shallowest])), cleanup((cleanup(t_inc), cleanup(t_full)))]) :-
    random_model(t_inc, 11, 5, 30),
    experience_triples(t_inc, Ts),
    append(First, Rest, Ts), length(First, 20), !,
    cleanup(t_inc),
    forall(member([P, A, N], First), add_transition(t_inc, P, A, N, _)),
    learn_model(t_inc, [search(S)]),
    forall(member([P, A, N], Rest),
           ( update_model(t_inc, P, A, N, Rebuilt),
             cleanup(t_full),
             experience_triples(t_inc, All),
             forall(member([P1, A1, N1], All), add_transition(t_full, P1, A1, N1, _)),
             learn_model(t_full, [search(S)]),
             forall(( member(C, Rebuilt), searched_tree(t_inc, C, TI) ),
                    ( searched_tree(t_full, C, TF), TI == TF )) )).

%   A split state is two records under its key (tree_reuse:node_kids/7): ss(S, BRef,
%   Skip) first, BRef the reference of the other, kc(Kids, Cands). After updates that
%   replaced states, some only their ss/3 record and some both, every key holds just
%   those two: no kc/2 record left behind, none referenced that is gone.
test(split_states_are_two_records_a_key, [cleanup(cleanup(t_ss))]) :-
    random_model(t_ss, 11, 5, 40),
    experience_triples(t_ss, Ts),
    append(First, Rest, Ts), length(First, 20), !,
    cleanup(t_ss),
    forall(member([P, A, N], First), add_transition(t_ss, P, A, N, _)),
    learn_model(t_ss, [search(paper)]),
    forall(member([P, A, N], Rest), update_model(t_ss, P, A, N, _)),
    findall(Key, ( tree_reuse:memo_gen(t_ss, Tag, _), tree_reuse:state_key(Tag, Key) ),
            Keys),
    assertion(Keys \== []),
    forall(member(Key, Keys),
           ( findall(T-R, recorded(Key, T, R), Records),
             assertion(Records = [ss(_, BRef, _)-_, kc(_, _)-BRef]) )).

%   changed_cells/3 after each update in the paper's order: every cell whose tree
%   changed is among the cells it gives (plan.pl specialises only those again), and a
%   learn breaks the chain
test(changed_cells_cover_the_trees_an_update_changed, [cleanup(cleanup(t_cc))]) :-
    random_model(t_cc, 11, 5, 40),
    experience_triples(t_cc, Ts),
    append(First, Rest, Ts), length(First, 20), !,
    cleanup(t_cc),
    forall(member([P, A, N], First), add_transition(t_cc, P, A, N, _)),
    learn_model(t_cc, [search(paper)]),
    model_generation(t_cc, GL),
    assertion(changed_cells(t_cc, GL, [])),
    foldl(changed_step(t_cc), Rest, 0, Known),
    assertion(Known > 0),
    learn_model(t_cc, [search(paper)]),
    assertion(\+ changed_cells(t_cc, GL, _)).

changed_step(M, [P, A, N], K0, K) :-
    model_generation(M, G0),
    findall(C-T, model_tree(M, C, T), Before),
    update_model(M, P, A, N, Rebuilt),
    findall(C-T, model_tree(M, C, T), After),
    findall(C, ( member(C-T, After), \+ ( member(C-T0, Before), T0 == T ) ), Moved),
    (   changed_cells(M, G0, Cells)
    ->  assertion(subtract(Moved, Cells, [])),
        assertion(msort(Rebuilt, Cells)),
        K is K0 + 1
    ;   K = K0
    ).

:- end_tests(consistency).

:- begin_tests(prediction).

test(unseen_value_without_other_is_unknown, [cleanup(retractall(tree:model_tree(t_pred, _, _)))]) :-
    assertz(tree:model_tree(t_pred, 1, split(cell(2), [a-leaf(class(x))], none))),
    assertz(tree:model_tree(t_pred, 2, split(action, [up-leaf(copy(1))], leaf(class(y))))),
    predict_percept(t_pred, [g, a], up, N1), N1 == [x, g],
    predict_percept(t_pred, [g, b], down, N2), N2 == [unknown, y],
    predict_percept(t_pred, [g, b, h], down, N3), N3 == [unknown, y, unknown].

test(no_tree_is_unknown) :-
    predict_percept(t_none, [a, b], up, N),
    N == [unknown, unknown].

test(bulk_prediction, [cleanup(cleanup(t_fig3))]) :-
    fig3(t_fig3),
    learn_model(t_fig3, []),
    experience_triples(t_fig3, Ts),
    findall([P, A], member([P, A, _], Ts), Qs),
    findall(N, member([_, _, N], Ts), Ns),
    predict_percepts(t_fig3, Qs, Ps),
    Ps == Ns.

:- end_tests(prediction).

%   cell 1 = a iff cells 1 and 2 agree: x1 = b needs a second test
xor_model(M) :-
    cleanup(M),
    forall(( member(X1, [a, b]), member(X2, [a, b]), member(X3, [a, b]) ),
             ( ( X1 == X2 -> Y = a ; Y = b ),
               add_transition(M, [X1, X2, X3], up, [Y, X2, X3], _) )).

%   cell 1 after `up`: a iff cells 2 and 3 agree (two tests); after `down`: cell 2's
%   label where cells 2 and 3 agree (Down `agree`), else cell 3's: one test each, and no
%   tree of depth 2 for the cell (the action and two cells); the `up` instance of
%   percept [b, b, b] is left out
fallback_model(M, Down) :-
    cleanup(M),
    forall(( member(X1, [a, b]), member(X2, [a, b]), member(X3, [a, b]),
             [X1, X2, X3] \== [b, b, b] ),
           ( ( X2 == X3 -> Y = a ; Y = b ),
             add_transition(M, [X1, X2, X3], up, [Y, X2, X3], _) )),
    forall(( member(X1, [a, b]), member(X2, [a, b]), member(X3, [a, b]),
             ( Down == agree -> X2 == X3 ; true ) ),
           add_transition(M, [X1, X2, X3], down, [X3, X2, X3], _)).

fallback_options([max_depth(2), search(shallowest), action_fallback(true)]).

:- begin_tests(action_fallback).

test(a_failed_cell_keeps_the_actions_that_have_a_tree, [nondet, cleanup(cleanup(t_fb))]) :-
    fallback_model(t_fb, all),
    fallback_options(Opts),
    learn_model(t_fb, Opts),
    model_stats(t_fb, St),
    St.failed == [], St.partial == [1],
    tree:cell_status(t_fb, 1, partial(2, [up])),
    searched_tree(t_fb, 1, split(action, [down-_], none)),
    predict_percept(t_fb, [a, a, b], down, D),
    D == [b, a, b],
    predict_percept(t_fb, [a, a, b], up, U),
    U == [unknown, a, b].

test(without_it_the_cell_predicts_nothing, [cleanup(cleanup(t_fb))]) :-
    fallback_model(t_fb, all),
    learn_model(t_fb, [max_depth(2), search(shallowest)]),
    model_stats(t_fb, St),
    St.failed == [1], St.partial == [],
    predict_percept(t_fb, [a, a, b], down, D),
    D == [unknown, a, b].

%   more instances cannot give `up` a tree: its misprediction rebuilds nothing
test(a_failed_action_is_not_searched_again, [cleanup(cleanup(t_fb))]) :-
    fallback_model(t_fb, all),
    fallback_options(Opts),
    learn_model(t_fb, Opts),
    update_model(t_fb, [b, b, b], up, [a, b, b], Rebuilt),
    \+ memberchk(1, Rebuilt),
    model_stats(t_fb, St),
    St.partial == [1], St.nodes =:= 0.

%   `down` seen where cells 2 and 3 agree reads cell 2; a percept where they differ
%   corrects it to cell 3, searched alone: the cell stays partial, `up` unsearched
test(another_action_is_searched_again_alone, [cleanup(cleanup(t_fb))]) :-
    fallback_model(t_fb, agree),
    fallback_options(Opts),
    learn_model(t_fb, Opts),
    predict_percept(t_fb, [a, a, b], down, D0),
    D0 \== [b, a, b],
    update_model(t_fb, [a, a, b], down, [b, a, b], Rebuilt),
    memberchk(1, Rebuilt),
    tree:cell_status(t_fb, 1, partial(2, [up])),
    predict_percept(t_fb, [b, b, a], down, D),
    D == [a, b, a].

test(checked, [throws(error(type_error(boolean, maybe), _))]) :-
    set_model_options(t_bad, [action_fallback(maybe)]).

:- end_tests(action_fallback).

:- begin_tests(budget).

test(learn_budget_spent_keeps_old_trees, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [max_depth(3)]),
    findall(C-T, model_tree(t_xor, C, T), Before),
    set_model_options(t_xor, [max_depth(3), learn_budget(1.0e-9)]),
    update_model(t_xor, [a, a, a], down, [b, a, a], Rebuilt),
    memberchk(1, Rebuilt),                  % cell 1 mispredicts: a rebuild was due ...
    findall(C-T, model_tree(t_xor, C, T), After),
    After == Before.                        % ... and, no budget left, kept its tree

test(learn_budget_in_a_full_build_leaves_cells_treeless, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [learn_budget(1.0e-9)]),
    \+ model_tree(t_xor, _, _),
    model_stats(t_xor, St),
    St.exhausted \== [].

test(learn_budget_checked, [error(domain_error(positive, 0))]) :-
    set_model_options(t_bad, [learn_budget(0)]).

test(node_budget_leaves_cell_treeless, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [node_budget(1)]),
    \+ model_tree(t_xor, 1, _),
    model_tree(t_xor, 2, leaf(copy(2))),
    model_stats(t_xor, St),
    St.exhausted == [1],
    St.failed == [],
    predict_percept(t_xor, [b, a, a], up, N),
    N == [unknown, a, a].

test(enough_budget_finds_tree, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [node_budget(2)]),
    model_tree(t_xor, 1, T),
    tree_depth(T, 2),
    model_stats(t_xor, St),
    St.exhausted == [],
    St.nodes =:= 2.

test(failed_cell_reported, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [max_depth(1)]),
    \+ model_tree(t_xor, 1, _),
    model_stats(t_xor, St),
    St.failed == [1],
    St.exhausted == [].

test(failed_cell_not_retried_on_update, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [max_depth(1)]),
    update_model(t_xor, [a, a, a], down, [b, a, a], Rebuilt),
    \+ memberchk(1, Rebuilt).

%   cell 1 needs two expansions; the second one starts well after a microsecond
test(time_limit_leaves_cell_treeless, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [time_limit(1.0e-6)]),
    \+ model_tree(t_xor, 1, _),
    model_stats(t_xor, St),
    St.exhausted == [1],
    model_tree(t_xor, 3, leaf(copy(3))).

test(budget_options_recorded_and_reused, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [node_budget(1), search(shallowest), max_depth(2)]),
    model_option(t_xor, node_budget, 1),
    model_option(t_xor, search, shallowest),
    model_option(t_xor, max_depth, 2),
    update_model(t_xor, [a, b, a], down, [b, b, a], Rebuilt),
    memberchk(1, Rebuilt),                 % retried, and out of budget again
    model_stats(t_xor, St),
    St.exhausted == [1].

test(bad_option_rejected, [throws(error(domain_error(_, deepest), _))]) :-
    learn_model(t_bad, [search(deepest)]).

test(set_options_replace_those_updates_use, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    learn_model(t_xor, [max_depth(1)]),
    model_stats(t_xor, St0),
    St0.failed == [1],
    set_model_options(t_xor, [max_depth(2), search(shallowest), shape(3, 1)]),
    findall(K-V, model_option(t_xor, K, V), KVs),
    msort(KVs, Sorted),
    Sorted == [abstain-true, action_fallback-false, colour_first-false, learn_budget-inf,
               max_depth-2,
               memo_limit-400000,
               memo_memory-512, node_budget-inf, own_first-false, search-shallowest,
               searched_laws-false, time_limit-inf],
    clear_model(t_xor),
    learn_model(t_xor, []),                 % depth 3: cell 1 has a tree
    model_tree(t_xor, 1, _),
    set_model_options(t_xor, [max_depth(1)]),
    update_model(t_xor, [a, b, b], down, [a, b, b], Rebuilt),
    memberchk(1, Rebuilt),                  % mispredicted, rebuilt within depth 1: none
    model_stats(t_xor, St),
    St.failed == [1].

test(set_options_validated, [throws(error(domain_error(search_order, deepest), _))]) :-
    set_model_options(t_bad, [search(deepest)]).

test(set_options_bad_budget_keeps_old, [cleanup(cleanup(t_xor))]) :-
    xor_model(t_xor),
    set_model_options(t_xor, [max_depth(2)]),
    catch(set_model_options(t_xor, [node_budget(0)]), error(_, _), true),
    model_option(t_xor, max_depth, 2).

:- end_tests(budget).

:- begin_tests(memo).

test(second_build_hits_cache, [cleanup(cleanup(t_memo))]) :-
    random_model(t_memo, 5, 6, 60),
    learn_model(t_memo, [search(paper)]),
    model_stats(t_memo, S1),
    findall(C-T, model_tree(t_memo, C, T), Trees1),
    learn_model(t_memo, [search(paper)]),
    model_stats(t_memo, S2),
    findall(C-T, model_tree(t_memo, C, T), Trees2),
    Trees1 == Trees2,
    S2.nodes =< S1.nodes,
    (   S1.nodes > 0 -> S2.cache_hits > 0 ; true ).

test(clear_memo_starts_cold, [cleanup(cleanup(t_memo))]) :-
    random_model(t_memo, 5, 6, 60),
    learn_model(t_memo, []),
    model_stats(t_memo, S1),
    clear_memo(t_memo),
    learn_model(t_memo, []),
    model_stats(t_memo, S2),
    S2.nodes =:= S1.nodes.

test(memo_forgotten_when_experience_cleared, [cleanup(cleanup(t_memo))]) :-
    random_model(t_memo, 5, 6, 60),
    learn_model(t_memo, []),
    random_model(t_memo, 6, 6, 60),            % clears and refills the store
    learn_model(t_memo, []),
    model_consistent(t_memo, V),
    V == [].

%   the cap of one search's answers (tree_reuse:set_memo_cap/2): an answer on a set of
%   80,000 instances takes about 10 KB, so 1 MB holds about a hundred of them
test(memo_cap_counts_the_answers_bytes, [cleanup(tree_reuse:forget_memo(t_cap))]) :-
    tree_reuse:forget_memo(t_cap),
    tree_reuse:set_memo_cap(t_cap, 1),
    S is (1 << 80000) - 2,
    aggregate_all(count, ( between(1, 200, _), tree_reuse:memo_room(t_cap, S) ), Room),
    Room =:= 1048576 // (300 + 80008 // 8),
    \+ tree_reuse:memo_room(t_cap, 2),      % full, small or not
    tree_reuse:forget_memo(t_cap),          % forgotten: room again
    tree_reuse:memo_room(t_cap, S),
    tree_reuse:set_memo_cap(t_cap, inf),
    forall(between(1, 200, _), tree_reuse:memo_room(t_cap, S)).

:- end_tests(memo).

%   A plain reference BuildTree, written straight from docs/reconstruction.md#the-learner
%   with lists and no
%   memo, pruning or bitsets: the optimised learner must return exactly its trees.
%   Instances are i(Values, Class), Values the n cells then the action.
ref_tree(Insts, NC, Search, Cell, Max, Tree) :-
    (   Search == paper
    ->  ref_build(Insts, NC, paper, Cell, Max, Tree0)
    ;   ( Search == shallowest -> Mode = frame ; Mode = paper ),
        between(0, Max, L), ref_build(Insts, NC, Mode, Cell, L, Tree0)
    ->  true
    ;   Tree0 = none
    ),
    !,
    Tree = Tree0.
ref_tree(_, _, _, _, _, none).

ref_build(Insts, NC, Mode, Cell, R, Tree) :-
    (   ref_leaf(Insts, NC, Mode, Cell, Leaf)
    ->  Tree = leaf(Leaf)
    ;   R > 0,
        Insts = [i(Vs, _)|_], length(Vs, NA),
        R1 is R - 1,
        findall(NU-J-Bs-O,
                ( between(1, NA, J), ref_split(Insts, NC, Mode, Cell, J, Bs, O, U), NU is -U ),
                Cands),
        keysort(Cands, Sorted),          % stable: ties stay in index order
        member(_-J-Bs-O, Sorted),
        maplist(ref_branch(NC, Mode, Cell, R1), Bs, Branches),
        !,
        ( J =< NC -> Attr = cell(J) ; Attr = action ),
        ( O = o(OL, _) -> OT = leaf(OL) ; OT = none ),
        Tree = split(Attr, Branches, OT)
    ).

ref_branch(_, _, _, _, V-leaf(L)-_, V-leaf(L)) :- !.
ref_branch(NC, Mode, Cell, R1, V-node-Sub, V-T) :-
    ref_build(Sub, NC, Mode, Cell, R1, T).

ref_leaf(Insts, NC, Mode, Cell, Leaf) :-
    (   Mode == frame, ref_predictive(Insts, Cell)
    ->  Leaf = copy(Cell)
    ;   Insts = [i(_, K)|_], forall(member(i(_, K1), Insts), K1 == K)
    ->  Leaf = class(K)
    ;   between(1, NC, J), ref_predictive(Insts, J)
    ->  Leaf = copy(J)
    ).

ref_predictive(Insts, J) :-
    forall(member(i(Vs, K), Insts), nth1(J, Vs, K)).

ref_split(Insts, NC, Mode, Cell, J, Branches, Other, U) :-
    findall(V, ( member(i(Vs, _), Insts), nth1(J, Vs, V) ), Vs0),
    sort(Vs0, Values),
    Values = [_, _|_],
    findall(V-Kind-Sub,
            ( member(V, Values),
              include([i(Vs, _)]>>nth1(J, Vs, V), Insts, Sub),
              ( ref_leaf(Sub, NC, Mode, Cell, L) -> Kind = leaf(L) ; Kind = node ) ),
            Kids),
    findall(L, member(_-leaf(L)-_, Kids), Ls0),
    msort(Ls0, Ls), clumped(Ls, Counts),
    findall(g(N, NI, V1, L),
            ( member(L-N, Counts), N >= 2,
              findall(V-Sub, member(V-leaf(L)-Sub, Kids), [V1-_|VSs]),
              findall(X, ( member(_-S0, [V1-_|VSs]), true, X = S0 ), _),
              aggregate_all(sum(C), ( member(_-leaf(L)-S1, Kids), length(S1, C) ), NI) ),
            Groups),
    (   Groups == []
    ->  Branches = Kids, Other = none
    ;   ref_best_group(Groups, g(_, _, _, GL)),
        exclude([_-Kd-_]>>(Kd == leaf(GL)), Kids, Branches),
        findall(I, ( member(_-leaf(GL)-S2, Kids), member(I, S2) ), OSub),
        Other = o(GL, OSub)
    ),
    (   Other = o(OL, OS) -> All = [x-leaf(OL)-OS|Branches] ; All = Branches ),
    findall(K, member(i(_, K), Insts), Ks0), sort(Ks0, Ks),
    foldl(ref_class_u(All), Ks, 0, U).

ref_best_group([G|Gs], Best) :-
    foldl([g(N, I, V, L), g(N0, I0, V0, L0), B]>>
          (   ( N > N0 ; N =:= N0, I > I0 ; N =:= N0, I =:= I0, V @< V0 )
          ->  B = g(N, I, V, L) ; B = g(N0, I0, V0, L0) ),
          Gs, G, Best).

ref_class_u(Kids, K, U0, U) :-
    aggregate_all(count, member(_-leaf(class(K))-_, Kids), KK),
    aggregate_all(count, ( member(_-leaf(copy(_))-S, Kids), memberchk(i(_, K), S) ), P),
    aggregate_all(count, ( member(_-node-S, Kids), memberchk(i(_, K), S) ), N),
    (   KK + P + N =:= 0 -> U = U0 ; U is U0 + (KK + P) rdiv (KK + P + N) ).

ref_instances(M, Cell, Insts) :-
    findall(i(Vs, K),
            ( experience_instance(M, _, P, A, N), P =.. [_|Ps], append(Ps, [A], Vs),
              arg(Cell, N, K) ),
            Insts).

:- begin_tests(reference).

test(learner_equals_reference,
     [ forall(( between(1, 8, Seed), member(S, [paper, shallowest_plain, shallowest]) )),
       cleanup(cleanup(t_ref)) ]) :-
    NI is 12 + 4 * Seed,
    random_model(t_ref, Seed, 4, NI),
    learn_model(t_ref, [search(S), abstain(false)]),
    forall(between(1, 4, Cell),
           ( ref_instances(t_ref, Cell, Insts),
             ref_tree(Insts, 4, S, Cell, 3, Ref),
             ( model_tree(t_ref, Cell, T) -> true ; T = none ),
             assertion(T == Ref) )).

test(update_equals_reference, [forall(member(S, [paper, shallowest])), cleanup(cleanup(t_ref))]) :-
    random_model(t_ref, 21, 4, 40),
    experience_triples(t_ref, Ts),
    length(First, 15), append(First, Rest, Ts),
    cleanup(t_ref),
    forall(member([P, A, N], First), add_transition(t_ref, P, A, N, _)),
    learn_model(t_ref, [search(S), abstain(false)]),
    forall(member([P, A, N], Rest),
           ( update_model(t_ref, P, A, N, Rebuilt),
             forall(member(Cell, Rebuilt),
                    ( ref_instances(t_ref, Cell, Insts),
                      ref_tree(Insts, 4, S, Cell, 3, Ref),
                      ( model_tree(t_ref, Cell, T) -> true ; T = none ),
                      assertion(T == Ref) )) )).

:- end_tests(reference).

%   The alike fill works on each tree's form (its copies numbered) once per form
%   (tree_alike:fill_pair/5): trees that differ only in the cells they copy each get
%   their own copies back, and trees whose copies part differently are not one form.
:- begin_tests(alike_forms).

test(trees_of_one_form_keep_their_own_copies) :-
    T1 = split(cell(5), [a-leaf(copy(1)), b-leaf(copy(1))], none),
    T2 = split(cell(5), [a-leaf(copy(2)), b-leaf(copy(2))], none),
    T3 = split(cell(5), [a-leaf(copy(3)), b-leaf(copy(3)), c-leaf(copy(3))], none),
    T4 = split(cell(5), [a-leaf(copy(4)), b-leaf(copy(9))], none),
    tree_alike:alike_fill([1-T1, 2-T2, 3-T3, 4-T4], Filled),
    assertion(Filled == [ 1-split(cell(5), [a-leaf(copy(1)), b-leaf(copy(1)),
                                            c-leaf(copy(1))], none),
                          2-split(cell(5), [a-leaf(copy(2)), b-leaf(copy(2)),
                                            c-leaf(copy(2))], none),
                          3-T3,
                          4-T4 ]),
    tree_alike:alike_fill_unguarded([2-T2, 1-T1, 3-T3], Filled2),
    assertion(Filled2 = [2-split(_, [_, _, c-leaf(copy(2))], none),
                         1-split(_, [_, _, c-leaf(copy(1))], none), 3-T3]).

:- end_tests(alike_forms).
