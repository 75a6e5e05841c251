:- module(goal,
          [ goal_shape/3,               % +Model, +H, +W
            add_goal_pair/4,            % +Model, +Percept, +Reward, -New
            observe_goal_pair/5,        % +Model, +Percept, +Reward, -New, -Induced
            induce_goal/2,              % +Model, -Found
            induce_goal/3,              % +Model, +Options, -Found
            set_goal_bounds/2,          % +Model, +Bounds
            set_goal_twins/2,           % +Model, +Twins
            goal_holds/2,               % +Model, +Percept
            goal_state_test/2,          % +Model, -Test
            state_test_holds/2,         % +Test, +State
            goal_view_test/2,           % +Model, -Test
            view_test_holds/2,          % +Test, +Access
            goal_rule/2,                % +Model, -Text
            goal_rule_terms/2,          % +Model, -Terms
            set_goal_rule_terms/2,      % +Model, +Terms
            goal_pairs/2,               % +Model, -Pairs
            set_goal_pairs/2,           % +Model, +Pairs
            clear_goal/1,               % +Model
            goal_pair_count/3,          % +Model, -Positives, -Negatives
            goal_features/3,            % +Model, +Percept, -Features
            goal_literal/1,             % @Literal
            mission_support_clause/1,   % ?Clause
            mission_literal/1,          % @Literal
            mission_key_spec/4,         % +Model, +Cells, +Ring, -Spec
            mission_key/3,              % +Spec, +Values, -Key
            mission_reference/3,        % +Model, +Percept, -Place
            seen_percept/2              % +Model, +Percept
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(error)).
:- use_module(library(option)).
:- use_module(library(pairs)).
:- use_module(library(aggregate)).
:- use_module(library(yall)).
:- use_module(vocabulary).
:- use_module(label_features).

/** <module> Goal test by constructive induction from <percept, reward> pairs

LEAD1 (paper 3.2, docs/reconstruction.md#the-goal-test) learns what its goal is from reinforcement: it stores
every <percept, reward> pair it meets and induces the shortest rule, over features built
from spatial relations to the agent's cell, that holds in every rewarded percept and in no
unrewarded one. The rule is kept and refined across worlds: a percept that passes the test
but is not rewarded is stored as a new negative, and the next induce_goal/2 excludes it.

## Views and the agent's cell

A percept is a list of H*W label atoms, row by row (goal_shape/3 gives H and W). The agent's
cell is the cell labelled `agent` if there is one (an allocentric view), else the centre
cell, row H//2, column W//2 (0-based; an egocentric view). A cell at row R, column C has the
offset DR = (R - AR + H//2) mod H - H//2, DC = (C - AC + W//2) mod W - W//2 from the agent's
cell (AR, AC) and the distance |DR| + |DC|: Manhattan distance on the torus view. In an
egocentric view of odd size (torus or bounded) this is the plain offset from the centre
(the wrap never shortens it); in an allocentric view it is right for a torus world and wraps
at the edges of a bounded one (a known limitation). The distances run 0..H//2 + W//2.
Any label atom is allowed; `unknown` (a cell the world model cannot predict) is just another
label: a positive literal never matches it, a `none_within` literal counts it as not-L.

## Features and literals

A percept has these features (its near and at features are computed once, when it is
stored; its within features are derived from its near features at induction):

    near(L, D)          some cell at distance exactly D has label L
    within(L, D)        some cell at distance =< D has label L
    at(DR, DC, L)       the cell at offset (DR, DC) has label L

A rule's literals are these features and the negations of the `within` features, written

    none_within(L, D)   no cell at distance =< D has label L

Features and literals are integers whose order is the preference order used to break ties:
the distance literals first (smaller D first; at equal D near, then within, then
none_within; then by label), then the `at` literals (nearest offset first, then DR, DC,
label). Labels are ordered ground, sand, flower, tree, rock, water, wall, agent, unknown,
then any other label in the order this Prolog process first met it.

## Induction (induce_goal/3)

Every stored pair is one example; for each near and at feature, the positives and the
negatives that have it are kept as two bitsets, updated when a pair is added, so induction
never revisits percepts (a within feature's bitsets are ORs of near ones).

  1. No positive pair: no goal test (unless the current rule, e.g. one restored from a model
     file, is still consistent with the stored negatives: then it is kept).
  2. The current rule is kept if it is still consistent with every stored pair (the data only
     grows, so a rule that was the shortest stays the shortest): refinement happens exactly
     when a stored pair contradicts it.
  3. Otherwise the shortest conjunction of literals true in every positive and false in
     every negative, of at most max_literals(K) literals (default 3), found exhaustively
     (a literal is dropped when a literal earlier in the order is false in at least the same
     negatives; then a bounded hitting-set search over the negatives), ties broken by the
     lexicographically smallest sorted list of literals. The search gives up after
     search_budget(N) literal tests (default 200000) and goes on to 4.
  3b. In a mission model only (the vocabulary has mission slots; docs/minigrid.md#missions):
     otherwise two shortest conjunctions, one for the positives where some literal S
     holds and one for the others, each false in every negative, the pair with the
     fewest literals over the first 200 ways literals part the positives (split_rule/6),
     within its own search_budget(N); failing that, 4. A mission's goal is often two ways
     to one reward (GoToObject: `done` beside the object, or with it carried after a
     pick-up), which 4 writes as terms of chance coincidences.
  4. Otherwise a disjunction of conjunctions found greedily (sequential covering: seed the
     first uncovered positive, add the literal with the best FOIL gain until no negative is
     left, drop literals not needed, remove the covered positives, repeat; then drop terms
     the others cover).

With no negative pair the rule is `goal(_).`: every percept is a goal until one is not.

  5. Bounds (set_goal_bounds/2; default `first`, the above alone). Of literals that exclude
     the same negatives, step 3 keeps the first in the order: a distance met in the few
     positives so far (RedBlueDoors: `near(door_red_open, 5)`, the red door's distance in
     the first rewarded rooms). With `widest`, each distance literal of every term found
     is then replaced by the widest of its label and kind for which the term is still
     false in every negative: `within(L, D)` with the largest D (for `near(L, D)` too),
     `none_within(L, D)` with the smallest; a goal test that errs wide is corrected by the
     first predicted goal that is not rewarded, where a narrow one leaves goals unplanned.
     With `narrowest` (a failure test, which the planner never plans through: one that
     errs wide prunes the way to the goal), the narrowest for which the term still holds
     in every positive it held in: `within(L, D)` with the smallest D, `none_within(L, D)`
     with the largest. Only the grid's distance literals move; `at` and mission literals
     stay as found.

## The agent's step

observe_goal_pair/5 is what the behaviour control does with each <percept, reward> pair:
store it, and re-induce iff the current test disagrees with the reward on it (a false
positive becomes a negative and the test is refined; a missed reward becomes a positive).

## Model files

The model file module (rules.pl) writes and reads the goal test: goal_rule_terms/2 gives
the rule as readable literal terms, set_goal_rule_terms/2 takes them back (checking them);
goal_pairs/2 and set_goal_pairs/2 do the same for the stored pairs.

## Twin features

A model given set_goal_twins(Model, true) (our extension; the LEAD1 agent's `goal_twins`,
by default on an egocentric map the agent builds from a partial view) stores each percept
with these features besides:

    twin(DR, DC)        the label of the cell at offset (DR, DC) is held by exactly one
                        other grid cell

and a rule's literals include their negations, no_twin(DR, DC). They are coded as the
mission features are (the section "Mission features" below: negative integers, kind 5,
after the mission's), so in a tie they are preferred to the grid's literals: of "the
object ahead is a key" and "the object ahead is the other one of its kind", both true in
the rewarded percepts so far, the one that holds for every kind. What they relate is
the object ahead to the one of its kind seen elsewhere: MiniGrid's MemoryS7 rewards the
step beside the object at the corridor's end that matches the start room's, which the
agent's map keeps once seen. A label held by exactly two cells is rare elsewhere (walls,
floor and `unseen` fill many), so the features are few. The planner's distance bound
reads nothing from them (bound 0).

## Attributes

A percept may carry attribute values after its H*W grid cells (vocabulary.pl); the goal
test's features are relations between grid cells only, so a pair is stored with its grid
part, and goal_holds/2 looks at the grid part of a longer percept.
*/

:- det(goal_shape/3).
:- det(add_goal_pair/4).
:- det(observe_goal_pair/5).
:- det(induce_goal/2).
:- det(induce_goal/3).
:- det(goal_rule_terms/2).
:- det(set_goal_rule_terms/2).
:- det(goal_pairs/2).
:- det(set_goal_pairs/2).
:- det(clear_goal/1).
:- det(set_goal_bounds/2).
:- det(set_goal_twins/2).
:- det(goal_pair_count/3).
:- det(goal_features/3).

:- dynamic
    pair_/6,           % Model, Hash, Percept, Reward, H-W, Index among its reward's pairs
    count_/3,          % Model, Positives, Negatives
    feat_/2,           % Model, Feature: every feature met in some pair
    pbits_/3,          % Model, Feature, Bitset over the positives holding it
    nbits_/3,          % Model, Feature, Bitset over the negatives holding it
    rule_/2,           % Model, Terms: a list of conjunctions, each a sorted list of literals
    check_/3,          % Model, H-W-AgentIndex, Checks: the rule compiled for one agent cell
    tail_/3,           % Model, Hash, Values: a stored percept's values the test does not read
    layout_/4,         % Attributes, H, W, Layout: mission_layout/4's cache
    label_/2,          % Label, Index
    bounds_/2,         % Model, Bounds: widest or narrowest (set_goal_bounds/2)
    twins_/1,          % Model: its percepts have twin features (set_goal_twins/2)
    offsets_/4.        % H, W, AgentIndex, per-cell feature bases

label_(ground, 0).
label_(sand, 1).
label_(flower, 2).
label_(tree, 3).
label_(rock, 4).
label_(water, 5).
label_(wall, 6).
label_(agent, 7).
label_(unknown, 8).

label_index(L, I) :-
    (   label_(L, I0)
    ->  I = I0
    ;   with_mutex(goal_labels,
                   (   label_(L, I0)
                   ->  I = I0
                   ;   aggregate_all(max(J), label_(_, J), Max),
                       I is Max + 1,
                       assertz(label_(L, I))
                   ))
    ).

                 /*******************************
                 *      FEATURE ENCODING        *
                 *******************************/

% kinds: 0 near, 1 within, 2 none_within, 3 at
lit_code(G, D, K, DR, DC, Li, F) :-
    F is ((((G*128 + D)*4 + K)*256 + DR + 128)*256 + DC + 128)*1024 + Li.

lit_decode(F, G, D, K, DR, DC, Li) :-
    Li is F mod 1024, F1 is F // 1024,
    DC is F1 mod 256 - 128, F2 is F1 // 256,
    DR is F2 mod 256 - 128, F3 is F2 // 256,
    K is F3 mod 4, F4 is F3 // 4,
    D is F4 mod 128, G is F4 // 128.

%   lit_term(?Lit, ?Term): a literal integer and its readable term
%   near(L, D), within(L, D), none_within(L, D), at(DR, DC, L).
lit_term(F, T) :-
    integer(F), F < 0, !,
    mission_lit_term(F, T).
lit_term(F, T) :-
    integer(F), !,
    lit_decode(F, _, D, K, DR, DC, Li),
    label_(L, Li),
    kind_term(K, L, D, DR, DC, T).
lit_term(F, T) :-
    mission_literal(T), !,
    mission_lit_term(F, T).
lit_term(F, T) :-
    term_kind(T, G, D, K, DR, DC, L),
    label_index(L, Li),
    lit_code(G, D, K, DR, DC, Li, F).

kind_term(0, L, D, _, _, near(L, D)).
kind_term(1, L, D, _, _, within(L, D)).
kind_term(2, L, D, _, _, none_within(L, D)).
kind_term(3, L, _, DR, DC, at(DR, DC, L)).

term_kind(near(L, D), 0, D, 0, 0, 0, L).
term_kind(within(L, D), 0, D, 1, 0, 0, L).
term_kind(none_within(L, D), 0, D, 2, 0, 0, L).
term_kind(at(DR, DC, L), 1, D, 3, DR, DC, L) :- D is abs(DR) + abs(DC).

%   the stored feature a literal tests, and whether the literal negates it
lit_feature(F, Feat, Neg) :-
    lit_decode(F, G, D, K, DR, DC, Li),
    (   K =:= 2
    ->  Neg = true, lit_code(G, D, 1, DR, DC, Li, Feat)
    ;   Neg = false, Feat = F
    ).

                 /*******************************
                 *            SHAPE             *
                 *******************************/

%!  goal_shape(+Model, +H:positive_integer, +W:positive_integer) is det.
%
%   Set the view shape of Model's percepts (rows, columns), in the model's one store of
%   shape and vocabulary (vocabulary:set_model_shape/3). It may change between worlds:
%   features are relations to the agent's cell, so stored pairs and the rule keep their
%   meaning in a view of another size.
goal_shape(Model, H, W) :-
    set_model_shape(Model, H, W).

goal_model_shape(Model, H, W) :-
    (   vocabulary:model_shape(Model, H0, W0)
    ->  H = H0, W = W0
    ;   throw(error(existence_error(goal_shape, Model),
                    context(goal:goal_shape/3,
                            'no view shape for this model: call goal_shape/3 first')))
    ).

%   grid_part(+Model, +H, +W, +Percept, -Grid): the H*W grid cells of Percept, which may
%   also carry Model's attribute values after them
%!  seen_percept(+Model, +Percept:list) is semidet.
%
%   Percept's grid part was stored as a pair of Model (with either reward): the agent has
%   been there. The planner's novelty exploration plans to percepts that fail this.
seen_percept(Model, Percept0) :-
    goal_model_shape(Model, H, W),
    goal_view(Model, H, W, Percept0, Percept),
    term_hash(Percept, Hash),
    pair_(Model, Hash, Percept, _, _, _),
    !.

grid_part(Model, H, W, Percept, Grid) :-
    N is H*W,
    (   is_list(Percept), length(Percept, Len), Len > N,
        catch(model_percept_size(Model, Len), _, fail)
    ->  length(Grid, N),
        append(Grid, _, Percept)
    ;   Grid = Percept
    ).

                 /*******************************
                 *          FEATURES            *
                 *******************************/

%!  goal_features(+Model, +Percept:list, -Features:list) is det.
%
%   The features of Percept, as readable terms near(L, D), within(L, D), at(DR, DC, L)
%   (and the mission and twin features where Model has them), in the preference order.
goal_features(Model, Percept0, Features) :-
    goal_model_shape(Model, H, W),
    goal_view(Model, H, W, Percept0, Percept),
    check_view(Model, Percept, H, W),
    view_features(Model, Percept, H, W, Fs0),
    MaxD is H // 2 + W // 2,
    findall(F, ( member(N, Fs0), N >= 0, lit_decode(N, 0, D0, 0, _, _, Li),
                 between(D0, MaxD, D), lit_code(0, D, 1, 0, 0, Li, F) ), Ws),
    append(Fs0, Ws, Fs1),
    sort(Fs1, Fs),
    maplist(lit_term, Fs, Features).

check_percept(Percept, H, W) :-
    N is H*W,
    (   is_list(Percept)
    ->  true
    ;   type_error(list, Percept)
    ),
    length(Percept, Len),
    (   Len =:= N
    ->  true
    ;   format(string(Msg), "a percept of a ~d x ~d view has ~d cells, this one has ~d: ~q",
               [H, W, N, Len, Percept]),
        throw(error(domain_error(percept_length(N), Len), context(goal:add_goal_pair/4, Msg)))
    ),
    (   member(L, Percept), \+ atom(L)
    ->  format(string(Msg), "a percept cell must be a label atom, not ~q, in ~q", [L, Percept]),
        throw(error(type_error(atom, L), context(goal:add_goal_pair/4, Msg)))
    ;   true
    ).

agent_index(Percept, H, W, I) :-
    (   nth0(I0, Percept, agent)
    ->  I = I0
    ;   I is (H // 2)*W + W // 2
    ).

%   percept_features(+P, +H, +W, -Features): the near and at feature integers of P, each
%   once (the within features are derived from the near ones when needed)
percept_features(P, H, W, Fs) :-
    agent_index(P, H, W, A),
    offsets(H, W, A, Offs),
    cells(P, Offs, Ats, Nears),
    sort(Nears, NearsS),
    append(NearsS, Ats, Fs).

%   offsets(+H, +W, +A, -Offs): per cell, the codes of at(DR, DC, L) and near(L, D) with
%   label index 0, so that adding the label's index gives the feature (cached)
offsets(H, W, A, Offs) :-
    (   offsets_(H, W, A, Offs0)
    ->  Offs = Offs0
    ;   AR is A // W, AC is A mod W,
        N is H*W - 1,
        findall(AtBase-NearBase,
                ( between(0, N, I),
                  R is I // W, C is I mod W,
                  DR is (R - AR + H // 2) mod H - H // 2,
                  DC is (C - AC + W // 2) mod W - W // 2,
                  D is abs(DR) + abs(DC),
                  lit_code(1, D, 3, DR, DC, 0, AtBase),
                  lit_code(0, D, 0, 0, 0, 0, NearBase) ),
                Offs),
        assertz(offsets_(H, W, A, Offs))
    ).

cells([], [], [], []).
cells([L|Ls], [AtB-NearB|Os], [At|Ats], [Near|Nears]) :-
    label_index(L, Li),
    At is AtB + Li,
    Near is NearB + Li,
    cells(Ls, Os, Ats, Nears).

                 /*******************************
                 *            PAIRS             *
                 *******************************/

%!  add_goal_pair(+Model, +Percept:list, +Reward:integer, -New:boolean) is det.
%
%   Store the pair <Percept, Reward> (Reward 0 or 1) of Model; New is `true` iff it was not
%   stored before (identical pairs are stored once). Percept must have H*W label atoms. A
%   percept already stored with the other reward raises an error naming it.
add_goal_pair(Model, Percept0, Reward, New) :-
    must_be(atom, Model),
    goal_model_shape(Model, H, W),
    goal_view(Model, H, W, Percept0, Percept),
    (   is_list(Percept), ground(Percept), ( Reward == 0 ; Reward == 1 ),
        term_hash(Percept, Hash),
        pair_(Model, Hash, Percept, R0, _, _), R0 =\= Reward
    ->  contradiction_message(Model, Hash, Percept, Percept0, H, W, R0, Reward, Msg),
        throw(error(lead1_reward_contradiction(Msg), context(goal:add_goal_pair/4, _)))
    ;   true
    ),
    add_goal_pair(Model, H, W, Percept, Reward, New),
    (   New == true, is_list(Percept0), append(Percept, Tail, Percept0), Tail \== []
    ->  term_hash(Percept, Hash),       % for the message of a contradicting reward
        assertz(tail_(Model, Hash, Tail))
    ;   true
    ).

add_goal_pair(Model, H, W, Percept, Reward, New) :-
    (   ( Reward == 0 ; Reward == 1 )
    ->  true
    ;   throw(error(domain_error(reward, Reward),
                    context(goal:add_goal_pair/4, 'a reward is the integer 0 or 1')))
    ),
    check_view(Model, Percept, H, W),
    term_hash(Percept, Hash),
    (   pair_(Model, Hash, Percept, R0, _, _)
    ->  (   R0 =:= Reward
        ->  New = false
        ;   contradiction_message(Model, Hash, Percept, Percept, H, W, R0, Reward, Msg),
            throw(error(lead1_reward_contradiction(Msg), context(goal:add_goal_pair/4, _)))
        )
    ;   view_features(Model, Percept, H, W, Fs),
        store_pair(Model, Hash, Percept, Reward, H-W, Fs),
        New = true
    ).

%!  observe_goal_pair(+Model, +Percept:list, +Reward:integer, -New:boolean, -Induced:boolean) is det.
%
%   What the agent does with each <percept, reward> pair, in one call: add_goal_pair/4,
%   then, if the current goal test disagrees with Reward on Percept (it passes without
%   reward, or a rewarded percept fails it or there is no test yet), induce_goal/2.
%   Induced is `true` iff induce_goal/2 ran.
observe_goal_pair(Model, Percept, Reward, New, Induced) :-
    add_goal_pair(Model, Percept, Reward, New),
    (   goal_holds(Model, Percept) -> Test = 1 ; Test = 0 ),
    (   Test =:= Reward
    ->  Induced = false
    ;   induce_goal(Model, _),
        Induced = true
    ).

store_pair(Model, Hash, Percept, Reward, Shape, Fs) :-
    (   count_(Model, P0, N0) -> true ; P0 = 0, N0 = 0 ),
    (   Reward =:= 1
    ->  Index = P0, P is P0 + 1, N = N0,
        maplist(set_bit(pbits_, Model, Index), Fs)
    ;   Index = N0, N is N0 + 1, P = P0,
        maplist(set_bit(nbits_, Model, Index), Fs)
    ),
    retractall(count_(Model, _, _)),
    assertz(count_(Model, P, N)),
    assertz(pair_(Model, Hash, Percept, Reward, Shape, Index)).

set_bit(Table, Model, Index, F) :-
    Old =.. [Table, Model, F, B0],
    (   retract(Old)
    ->  true
    ;   B0 = 0,
        (   feat_(Model, F) -> true ; assertz(feat_(Model, F)) )
    ),
    B is B0 \/ (1 << Index),
    New =.. [Table, Model, F, B],
    assertz(New).

%!  goal_pair_count(+Model, -Positives:integer, -Negatives:integer) is det.
%
%   How many rewarded and unrewarded percepts Model has stored.
goal_pair_count(Model, P, N) :-
    (   count_(Model, P0, N0) -> P = P0, N = N0 ; P = 0, N = 0 ).

%!  clear_goal(+Model) is det.
%
%   Forget Model's pairs and rule (its shape stays).
clear_goal(Model) :-
    must_be(atom, Model),
    retractall(pair_(Model, _, _, _, _, _)),
    retractall(tail_(Model, _, _)),
    retractall(count_(Model, _, _)),
    retractall(feat_(Model, _)),
    retractall(pbits_(Model, _, _)),
    retractall(nbits_(Model, _, _)),
    set_rule(Model, none).

set_rule(Model, Rule) :-
    retractall(rule_(Model, _)),
    retractall(check_(Model, _, _)),
    (   Rule == none
    ->  true
    ;   assertz(rule_(Model, Rule))
    ).

                 /*******************************
                 *          INDUCTION           *
                 *******************************/

%!  induce_goal(+Model, -Found:boolean) is det.
%
%   induce_goal/3 with the default options.
induce_goal(Model, Found) :-
    induce_goal(Model, [], Found).

%!  induce_goal(+Model, +Options:list, -Found:boolean) is det.
%
%   Learn Model's goal test from all its stored pairs (see the module header for the
%   method); Found is `true` iff there is a goal test afterwards. Options:
%   max_literals(K) (default 3), the longest conjunction searched exhaustively;
%   search_budget(N) (default 200000), literal tests before the exhaustive search gives way
%   to the greedy one.
induce_goal(Model, Options, Found) :-
    must_be(atom, Model),
    option(max_literals(K), Options, 3),
    option(search_budget(Budget), Options, 200000),
    must_be(nonneg, K),
    must_be(nonneg, Budget),
    goal_pair_count(Model, NP, NN),
    AllPos is (1 << NP) - 1,
    AllNeg is (1 << NN) - 1,
    (   rule_(Model, Rule0),
        rule_consistent(Model, Rule0, AllPos, AllNeg)
    ->  Found = true
    ;   NP =:= 0
    ->  set_rule(Model, none),
        Found = false
    ;   NN =:= 0
    ->  set_rule(Model, [[]]),
        Found = true
    ;   literals(Model, AllPos, AllNeg, Lits),
        goal_model_shape(Model, H, W),
        mission_layout(Model, H, W, Layout),
        (   Layout == none -> Split = false ; Split = true ),
        catch(learn_rule(Lits, AllPos, AllNeg, K, Budget, Split, Rule0),
              goal_inseparable(Seed),
              inseparable(Model, Seed)),
        (   bounds_(Model, Bounds) -> true ; Bounds = first ),
        maplist(bound_term(Bounds, Lits, AllPos, AllNeg), Rule0, Rule),
        set_rule(Model, Rule),
        Found = true
    ).

%!  set_goal_bounds(+Model, +Bounds) is det.
%
%   How Model's later inductions bound the distance literals they find (the module
%   header, step 5): `first` (the default: as found), `widest` (a goal test) or
%   `narrowest` (a failure test). The current rule stays until a pair contradicts it.
set_goal_bounds(Model, Bounds) :-
    must_be(atom, Model),
    must_be(oneof([first, widest, narrowest]), Bounds),
    retractall(bounds_(Model, _)),
    (   Bounds == first -> true ; assertz(bounds_(Model, Bounds)) ).

%!  set_goal_twins(+Model, +Twins:boolean) is det.
%
%   Whether the percepts Model stores from now on have twin features (the section
%   "Twin features"): a percept stored before keeps the features it had, so this is set
%   once, before the first pair.
set_goal_twins(Model, Twins) :-
    must_be(atom, Model),
    must_be(boolean, Twins),
    retractall(twins_(Model)),
    (   Twins == true -> assertz(twins_(Model)) ; true ).

%   bound_term(+Bounds, +Lits, +AllPos, +AllNeg, +Term0, -Term): Term0 (a sorted list of
%   literals) with each grid distance literal moved to the widest or narrowest bound that
%   keeps the term false in every negative (widest) or true in every positive it holds
%   in (narrowest), one literal after another in the term's order
bound_term(first, _, _, _, Term, Term) :- !.
bound_term(Bounds, Lits, AllPos, AllNeg, Term0, Term) :-
    foldl(bound_literal(Bounds, Lits, AllPos, AllNeg), Term0, Term0, Term1),
    msort(Term1, Term).

bound_literal(Bounds, Lits, AllPos, AllNeg, L, T0, T) :-
    (   L >= 0,
        lit_decode(L, 0, D, K, _, _, Li),
        K =< 2,
        selectchk(L, T0, Others),
        foldl(lits_and(Lits), Others, AllPos-AllNeg, OP-ON),
        lits_and(Lits, L, OP-ON, P0-_),
        aggregate_all(max(Rank, W),
                      ( member(W-TP-TN, Lits), W >= 0,
                        lit_decode(W, 0, DW, KW, _, _, Li),
                        moves_to(Bounds, K, D, KW, DW, Rank),
                        bound_keeps(Bounds, TP, TN, OP, ON, P0) ),
                      max(_, Best))
    ->  T = [Best|Others]
    ;   T = T0
    ).

%   moves_to(+Bounds, +K, +D, +KW, +DW, -Rank): the literal of kind KW at distance DW is
%   one that kind K at D may move to (itself included; `near(L, 0)` not to `within(L, 0)`,
%   which is the same feature), Rank the higher the further
moves_to(widest, 0, D, 1, DW, DW) :- DW >= D, DW > 0.
moves_to(widest, 1, D, 1, DW, DW) :- DW >= D.
moves_to(widest, 2, D, 2, DW, R) :- DW =< D, R is -DW.
moves_to(narrowest, 1, D, 1, DW, R) :- DW =< D, R is -DW.
moves_to(narrowest, 2, D, 2, DW, DW) :- DW >= D.

bound_keeps(widest, _, TN, _, ON, _) :-
    TN /\ ON =:= 0.
bound_keeps(narrowest, TP, _, OP, _, P0) :-
    TP /\ OP /\ P0 =:= P0.

lits_and(Lits, L, P0-N0, P-N) :-
    memberchk(L-TP-TN, Lits),
    P is P0 /\ TP,
    N is N0 /\ TN.

%   literal_bits(+Model, +Lit, +AllPos, +AllNeg, -TruePos, -TrueNeg)
literal_bits(Model, Lit, AllPos, AllNeg, TP, TN) :-
    Lit < 0, !,
    mission_positive(Lit, F, Neg),
    feature_bits(Model, F, PB, NB),
    (   Neg == true
    ->  TP is AllPos xor PB, TN is AllNeg xor NB
    ;   TP = PB, TN = NB
    ).
literal_bits(Model, Lit, AllPos, AllNeg, TP, TN) :-
    lit_decode(Lit, _, D, K, _, _, Li),
    (   ( K =:= 0 ; K =:= 3 )
    ->  feature_bits(Model, Lit, TP, TN)
    ;   within_bits(Model, Li, D, 0, 0, PB, NB),
        (   K =:= 1
        ->  TP = PB, TN = NB
        ;   TP is AllPos xor PB, TN is AllNeg xor NB
        )
    ).

feature_bits(Model, F, PB, NB) :-
    ( pbits_(Model, F, PB0) -> PB = PB0 ; PB = 0 ),
    ( nbits_(Model, F, NB0) -> NB = NB0 ; NB = 0 ).

%   within_bits(+Model, +Li, +D, +P0, +N0, -P, -N): OR of the bits of near(L, 0..D), Li
%   being L's index
within_bits(_, _, D, P, N, P, N) :-
    D < 0, !.
within_bits(Model, Li, D, P0, N0, P, N) :-
    lit_code(0, D, 0, 0, 0, Li, F),
    feature_bits(Model, F, PB, NB),
    P1 is P0 \/ PB, N1 is N0 \/ NB,
    D1 is D - 1,
    within_bits(Model, Li, D1, P1, N1, P, N).

rule_consistent(Model, Rule, AllPos, AllNeg) :-
    foldl(term_cover(Model, AllPos, AllNeg), Rule, 0-0, Pos-Neg),
    Pos =:= AllPos,
    Neg =:= 0.

term_cover(Model, AllPos, AllNeg, Term, P0-N0, P-N) :-
    foldl(lit_and(Model, AllPos, AllNeg), Term, AllPos-AllNeg, TP-TN),
    P is P0 \/ TP,
    N is N0 \/ TN.

lit_and(Model, AllPos, AllNeg, Lit, P0-N0, P-N) :-
    literal_bits(Model, Lit, AllPos, AllNeg, TP, TN),
    P is P0 /\ TP,
    N is N0 /\ TN.

%   literals(+Model, +AllPos, +AllNeg, -Lits): every literal of a met feature, as
%   Lit-TruePos-TrueNeg in the preference order: the near and at features, and for each
%   label met, within(L, D) and none_within(L, D) for D up to the largest distance met
literals(Model, AllPos, AllNeg, Lits) :-
    findall(F-PB-NB, ( feat_(Model, F), feature_bits(Model, F, PB, NB) ), Stored),
    findall(Li-D-PB-NB, ( member(F-PB-NB, Stored), F >= 0, lit_decode(F, 0, D, 0, _, _, Li) ), Nears),
    (   aggregate_all(max(D), member(_-D-_-_, Nears), MaxD0) -> MaxD = MaxD0 ; MaxD = -1 ),
    sort(Nears, NearsS),
    within_literals(NearsS, MaxD, AllPos, AllNeg, Withins),
    findall(NF-NP-NN, ( member(F-PB-NB, Stored), F < 0, mission_negation(F, NF),
                        NP is AllPos xor PB, NN is AllNeg xor NB ), Negations),
    append([Stored, Withins, Negations], Lits0),
    sort(Lits0, Lits).

within_literals([], _, _, _, []).
within_literals([Li-D0-PB-NB|Ns], MaxD, AllPos, AllNeg, Lits) :-
    label_near_bits(Ns, Li, Rest, Bits),
    cumulative(0, MaxD, Li, [D0-PB-NB|Bits], 0, 0, AllPos, AllNeg, Lits, Lits1),
    within_literals(Rest, MaxD, AllPos, AllNeg, Lits1).

label_near_bits([Li-D-PB-NB|Ns], Li, Rest, [D-PB-NB|Bits]) :- !,
    label_near_bits(Ns, Li, Rest, Bits).
label_near_bits(Ns, _, Ns, []).

cumulative(D, MaxD, _, _, _, _, _, _, Lits, Lits) :-
    D > MaxD, !.
cumulative(D, MaxD, Li, Bits, P0, N0, AllPos, AllNeg, [W-P-N, NW-NP-NN|Lits], Lits1) :-
    (   Bits = [D-PB-NB|Bits1]
    ->  P is P0 \/ PB, N is N0 \/ NB
    ;   Bits1 = Bits, P = P0, N = N0
    ),
    lit_code(0, D, 1, 0, 0, Li, W),
    lit_code(0, D, 2, 0, 0, Li, NW),
    NP is AllPos xor P, NN is AllNeg xor N,
    D1 is D + 1,
    cumulative(D1, MaxD, Li, Bits1, P, N, AllPos, AllNeg, Lits, Lits1).

learn_rule(Lits, AllPos, AllNeg, K, Budget, Split, Rule) :-
    convlist(candidate(AllPos, AllNeg), Lits, Cands0),
    undominated(Cands0, [], Cands),
    (   shortest_conjunction(Cands, AllNeg, K, Budget, Term)
    ->  Rule = [Term]
    ;   Split == true,
        split_rule(Lits, AllPos, AllNeg, K, Budget, Rule0)
    ->  Rule = Rule0
    ;   greedy_rule(Lits, AllPos, AllNeg, Rule)
    ).

%   split_rule(+Lits, +AllPos, +AllNeg, +K, +Budget, -Rule): two shortest conjunctions,
%   one for the positives where some literal S holds and one for the others, each false
%   in every negative; of every S (the first max_splits distinct ways literals part the
%   positives, in the preference order) the pair with the fewest literals, ties to the
%   earlier S. Fails if no S gives two within the budget. A mission model's goal is
%   often two ways to one reward (GoToObject: `done` with the object beside the agent,
%   or with it carried, after a pick-up); sequential covering grows each term from one
%   seed percept by gain and writes such a goal as terms of chance coincidences.
split_rule(Lits, AllPos, AllNeg, K, Budget, [T1, T2]) :-
    split_parts(Lits, AllPos, Parts),
    Counter = count(0),
    Best = best(none),
    catch(forall(member(P1, Parts),
                 try_split(Lits, P1, AllPos, AllNeg, K, Budget, Counter, Best)),
          goal_search_budget, true),
    arg(1, Best, found(_, T1, T2)).

max_splits(200).

split_parts(Lits, AllPos, Parts) :-
    max_splits(Max),
    foldl(split_part(AllPos), Lits, [], Rev),
    reverse(Rev, Parts0),
    length(Parts0, N),
    (   N > Max -> length(Parts, Max), append(Parts, _, Parts0) ; Parts = Parts0 ).

%   a literal's part of the positives (the smaller of it and its complement, so a literal
%   and its negation are one split), once
split_part(AllPos, _-TP-_, Acc, Out) :-
    P is TP /\ AllPos,
    Q is AllPos xor P,
    Part is min(P, Q),
    (   ( Part =:= 0 ; memberchk(Part, Acc) ) -> Out = Acc ; Out = [Part|Acc] ).

try_split(Lits, P1, AllPos, AllNeg, K, Budget, Counter, Best) :-
    P2 is AllPos xor P1,
    (   part_conjunction(Lits, P1, AllNeg, K, Budget, Counter, T1),
        part_conjunction(Lits, P2, AllNeg, K, Budget, Counter, T2)
    ->  length(T1, N1), length(T2, N2),
        N is N1 + N2,
        (   arg(1, Best, found(N0, _, _)), N0 =< N
        ->  true
        ;   nb_setarg(1, Best, found(N, T1, T2))
        )
    ;   true
    ).

%   the shortest conjunction true in every positive of Part, false in every negative
part_conjunction(Lits, Part, AllNeg, K, Budget, Counter, Term) :-
    convlist(part_candidate(Part, AllNeg), Lits, Cands0),
    undominated(Cands0, [], Cands),
    shortest_conjunction_(1, K, Cands, AllNeg, Budget, Counter, Term).

part_candidate(Part, AllNeg, L-TP-TN, L-TN) :-
    TP /\ Part =:= Part,
    TN =\= AllNeg.

%   candidate(+AllPos, +AllNeg, +Lit-TP-TN, -Lit-TN): a literal true in every positive and
%   false in some negative
candidate(AllPos, AllNeg, L-TP-TN, L-TN) :-
    TP =:= AllPos,
    TN =\= AllNeg.

%   undominated(+Cands, +Kept, -Result): drop a literal when one earlier in the order is
%   false in every negative it is false in (TrueNeg(earlier) is a subset of its TrueNeg)
undominated([], Kept, Cands) :-
    reverse(Kept, Cands).
undominated([L-T|Ls], Kept, Cands) :-
    (   member(_-T0, Kept), T0 /\ \T =:= 0
    ->  undominated(Ls, Kept, Cands)
    ;   undominated(Ls, [L-T|Kept], Cands)
    ).

shortest_conjunction(Cands, AllNeg, K, Budget, Term) :-
    Counter = count(0),
    catch(shortest_conjunction_(1, K, Cands, AllNeg, Budget, Counter, Term),
          goal_search_budget, fail).

shortest_conjunction_(Size, K, Cands, AllNeg, Budget, Counter, Term) :-
    Size =< K,
    findall(S, cover(Size, AllNeg, Cands, [], Budget, Counter, S), Sols),
    (   Sols = [_|_]
    ->  min_member(Term, Sols)
    ;   Size1 is Size + 1,
        shortest_conjunction_(Size1, K, Cands, AllNeg, Budget, Counter, Term)
    ).

%   cover(+K, +R, +Cands, +Acc, +Budget, +Counter, -Sol): Sol (sorted) extends Acc with at
%   most K literals, together false in every negative of the bitset R. Each solution must
%   exclude the negative of R that the fewest candidates exclude (of a sample), so the
%   search branches on those candidates only.
cover(_, R, _, Acc, _, _, Sol) :-
    R =:= 0, !,
    msort(Acc, Sol).
cover(1, R, Cands, Acc, Budget, Counter, Sol) :-
    !,
    member(L-T, Cands),
    tick(Counter, Budget),
    R /\ T =:= 0,
    msort([L|Acc], Sol).
cover(K, R, Cands, Acc, Budget, Counter, Sol) :-
    K > 1,
    hardest_negative(R, Cands, Budget, Counter, Bit),
    K1 is K - 1,
    member(L-T, Cands),
    T /\ Bit =:= 0,
    R1 is R /\ T,
    cover(K1, R1, Cands, [L|Acc], Budget, Counter, Sol).

hardest_negative(R, Cands, Budget, Counter, Bit) :-
    sample_bits(R, 8, Bits),
    findall(N-B,
            ( member(B, Bits),
              aggregate_all(count, ( member(_-T, Cands), T /\ B =:= 0 ), N),
              length(Cands, NC), tick(Counter, Budget, NC) ),
            NBs),
    min_member(_-Bit, NBs).

sample_bits(R, Max, Bits) :-
    (   ( R =:= 0 ; Max =:= 0 )
    ->  Bits = []
    ;   B is 1 << lsb(R),
        R1 is R xor B,
        Max1 is Max - 1,
        Bits = [B|Bits1],
        sample_bits(R1, Max1, Bits1)
    ).

tick(Counter, Budget) :-
    tick(Counter, Budget, 1).
tick(Counter, Budget, N) :-
    arg(1, Counter, C0),
    C is C0 + N,
    (   C > Budget
    ->  throw(goal_search_budget)
    ;   nb_setarg(1, Counter, C)
    ).

%   greedy_rule(+Lits, +AllPos, +AllNeg, -Rule): sequential covering
greedy_rule(Lits, AllPos, AllNeg, Rule) :-
    greedy_terms(AllPos, Lits, AllPos, AllNeg, Terms0),
    drop_covered_terms(Terms0, [], Terms),
    pairs_values(Terms, Rule).

greedy_terms(U, _, _, _, []) :-
    U =:= 0, !.
greedy_terms(U, Lits, AllPos, AllNeg, [TP-Term|Terms]) :-
    Seed is 1 << lsb(U),
    include(true_on(Seed), Lits, SeedLits),
    grow_term(SeedLits, U, AllNeg, Seed, [], Grown),
    prune_term(Grown, [], AllNeg, Pruned),
    pairs_keys(Pruned, Keys),
    maplist(lit_key, Keys, Term0),
    msort(Term0, Term),
    foldl(and_pos, Pruned, AllPos, TP),
    U1 is U /\ \TP,
    greedy_terms(U1, Lits, AllPos, AllNeg, Terms).

grow_term(_, _, N, _, Acc, Acc) :-
    N =:= 0, !.
grow_term(Lits, P, N, Seed, Acc, Term) :-
    P0 is popcount(P), N0 is popcount(N),
    Base is log(P0 / (P0 + N0)),
    foldl(best_gain(P, N, N0, Base), Lits, none, Best),
    (   Best = best(_, L-TP-TN)
    ->  P1 is P /\ TP,
        N1 is N /\ TN,
        grow_term(Lits, P1, N1, Seed, [L-TP-TN|Acc], Term)
    ;   throw(goal_inseparable(Seed))
    ).

inseparable(Model, Seed) :-
    Index is lsb(Seed),
    pair_(Model, _, Percept, 1, _, Index), !,
    format(string(Msg), "rewarded percept ~q has the features of an unrewarded one", [Percept]),
    throw(error(domain_error(separable_percept, Percept), context(goal:induce_goal/2, Msg))).

best_gain(P, N, N0, Base, L-TP-TN, Best0, Best) :-
    Pn is popcount(P /\ TP),
    Nn is popcount(N /\ TN),
    (   Nn < N0, Pn > 0
    ->  Gain is Pn * (log(Pn / (Pn + Nn)) - Base),
        (   Best0 = best(G0, _), G0 >= Gain
        ->  Best = Best0
        ;   Best = best(Gain, L-TP-TN)
        )
    ;   Best = Best0
    ).

%   prune_term(+Lits, +Kept, +AllNeg, -Term): drop each literal (last added first) that the
%   others do not need to exclude every negative
prune_term([], Kept, _, Kept).
prune_term([L|Ls], Kept, AllNeg, Term) :-
    append(Ls, Kept, Others),
    foldl(and_neg, Others, AllNeg, N),
    (   N =:= 0
    ->  prune_term(Ls, Kept, AllNeg, Term)
    ;   prune_term(Ls, [L|Kept], AllNeg, Term)
    ).

true_on(Seed, _-P-_) :- P /\ Seed =\= 0.
lit_key(L-_, L).
and_pos(_-P-_, A0, A) :- A is A0 /\ P.
and_neg(_-_-N, A0, A) :- A is A0 /\ N.
or_key(P-_, A0, A) :- A is A0 \/ P.

drop_covered_terms([], Kept, Terms) :-
    reverse(Kept, Terms).
drop_covered_terms([TP-T|Ts], Kept, Terms) :-
    foldl(or_key, Ts, 0, Later),
    foldl(or_key, Kept, Later, Others),
    (   TP /\ \Others =:= 0
    ->  drop_covered_terms(Ts, Kept, Terms)
    ;   drop_covered_terms(Ts, [TP-T|Kept], Terms)
    ).

                 /*******************************
                 *          THE TEST            *
                 *******************************/

%!  goal_holds(+Model, +Percept:list) is semidet.
%
%   True iff Percept passes Model's goal test; fails if Model has no goal test.
goal_holds(Model, Percept) :-
    goal_state_test(Model, Test),
    Test = test(_, _, H, W),
    T =.. [p|Percept],
    (   functor(T, _, N), N =:= H*W
    ->  true
    ;   grid_part(Model, H, W, Percept, Grid),
        check_percept(Grid, H, W)
    ),
    state_test_holds(Test, T).

%!  goal_state_test(+Model, -Test) is det.
%
%   Model's goal test, ready to be tried on many states by state_test_holds/2 (the
%   planner's), or `none` where Model has no goal test yet (then nothing passes it).
goal_state_test(Model, Test) :-
    (   rule_(Model, Rule)
    ->  goal_model_shape(Model, H, W),
        Test = test(Model, Rule, H, W)
    ;   Test = none
    ).

%!  state_test_holds(+Test, +State) is semidet.
%
%   State, a percept of Test's model as one compound p(V1, ..., VN) (its cells, then its
%   attributes), passes Test. State's form is not checked (goal_holds/2 checks a percept
%   given from outside); the checks per agent cell are compiled once and kept.
state_test_holds(test(Model, Rule, H, W), T) :-
    (   arg(A1, T, agent) -> A is A1 - 1 ; A is (H // 2)*W + W // 2 ),
    (   check_(Model, H-W-A, Checks)
    ->  true
    ;   compile_rule(Model, Rule, H, W, A, Checks),
        assertz(check_(Model, H-W-A, Checks))
    ),
    member(Term, Checks),
    term_holds(Term, T),
    !.

%!  goal_view_test(+Model, -Test) is det.
%
%   Model's goal test for states read cell by cell (view_test_holds/2: the planner's
%   view states, plan_view.pl), whose agent is the view's centre cell: the checks of
%   state_test_holds/2 for that cell, each with a mask of its cells (so that a check
%   of many cells looks up where its label is rather than reading every cell), or
%   `none` where Model has no goal test yet (then nothing passes it).
goal_view_test(Model, Test) :-
    (   rule_(Model, Rule)
    ->  goal_model_shape(Model, H, W),
        A is (H // 2)*W + W // 2,
        (   check_(Model, H-W-A, Checks)
        ->  true
        ;   compile_rule(Model, Rule, H, W, A, Checks),
            assertz(check_(Model, H-W-A, Checks))
        ),
        N is H*W,
        maplist(maplist(masked_check(N)), Checks, ViewChecks),
        Test = view_test(ViewChecks)
    ;   Test = none
    ).

masked_check(N, Check, Masked) :-
    masked_check_(Check, N, Masked).

masked_check_(any(Is, L), N, any(Is, Len, Mask, L)) :- cells_mask(N, Is, Len, Mask).
masked_check_(none(Is, L), N, none(Is, Len, Mask, L)) :- cells_mask(N, Is, Len, Mask).
masked_check_(mission(C), _, mission(C)).

cells_mask(N, Is, Len, Mask) :-
    length(Is, Len),
    functor(Mask, m, N),
    forall(member(I, Is), arg(I, Mask, 1)).

%!  view_test_holds(+Test, +Access) is semidet.
%
%   A state passes Test (goal_view_test/2), the state read through Access =
%   access(:Value, :CellOf, :Whole): call(Value, I, L) gives cell I's label,
%   call(CellOf, L, I) enumerates the grid cells I holding L, call(Whole, P) gives the
%   whole state as a percept compound (for mission checks). The same answer as
%   state_test_holds/2 on the whole state (tests/test_planner.py).
view_test_holds(view_test(Checks), Access) :-
    member(Term, Checks),
    view_term_holds(Term, Access),
    !.

view_term_holds([], _).
view_term_holds([C|Cs], Access) :-
    view_check_holds(C, Access),
    view_term_holds(Cs, Access).

view_check_holds(any(Is, Len, Mask, L), Access) :-
    some_cell(Is, Len, Mask, L, Access).
view_check_holds(none(Is, Len, Mask, L), Access) :-
    \+ some_cell(Is, Len, Mask, L, Access).
view_check_holds(mission(C), access(_, _, Whole)) :-
    call(Whole, T),
    mission_check_holds(C, T).

%   some_cell(+Cells, +Len, +Mask, +L, +Access) is semidet: a cell of Cells holds L:
%   few cells are read, many are found among the cells holding L
some_cell(Is, Len, Mask, L, access(Value, CellOf, _)) :-
    (   Len =< 16
    ->  member(I, Is), call(Value, I, V), V == L
    ;   call(CellOf, L, I), arg(I, Mask, B), B == 1
    ),
    !.

term_holds([], _).
term_holds([C|Cs], T) :-
    check_holds(C, T),
    term_holds(Cs, T).

check_holds(any(Cells, L), T) :-
    member(I, Cells), arg(I, T, L), !.
check_holds(none(Cells, L), T) :-
    \+ ( member(I, Cells), arg(I, T, L) ).
check_holds(mission(C), T) :-
    mission_check_holds(C, T).

compile_rule(Model, Rule, H, W, A, Checks) :-
    mission_layout(Model, H, W, Layout),
    AR is A // W, AC is A mod W,
    N is H*W,
    findall(I-DR-DC-D,
            ( between(1, N, I),
              R is (I - 1) // W, C is (I - 1) mod W,
              DR is (R - AR + H // 2) mod H - H // 2,
              DC is (C - AC + W // 2) mod W - W // 2,
              D is abs(DR) + abs(DC) ),
            Cells),
    maplist(compile_term(Layout-Cells), Rule, Checks).

compile_term(Cells, Term, Checks) :-
    maplist(compile_lit(Cells), Term, Checks).

compile_lit(Layout-Cells, Lit, Check) :-
    lit_term(Lit, T),
    (   mission_literal(T)
    ->  mission_compile(T, Layout, Cells, C),
        Check = mission(C)
    ;   compile_lit_(T, Cells, Check)
    ).

compile_lit_(near(L, D), Cells, any(Is, L)) :-
    findall(I, member(I-_-_-D, Cells), Is).
compile_lit_(within(L, D), Cells, any(Is, L)) :-
    findall(I, ( member(I-_-_-D1, Cells), D1 =< D ), Is).
compile_lit_(none_within(L, D), Cells, none(Is, L)) :-
    findall(I, ( member(I-_-_-D1, Cells), D1 =< D ), Is).
compile_lit_(at(DR, DC, L), Cells, any(Is, L)) :-
    findall(I, member(I-DR-DC-_, Cells), Is).

                 /*******************************
                 *         READABLE RULE        *
                 *******************************/

%!  goal_rule(+Model, -Text:string) is semidet.
%
%   Model's goal test as Prolog text, one clause per disjunct, e.g.
%   "goal(P) :- near(P, tree, 1)."; fails if Model has no goal test.
goal_rule(Model, Text) :-
    rule_(Model, Rule),
    maplist(term_text, Rule, Lines),
    atomic_list_concat(Lines, '\n', A),
    atom_string(A, Text).

term_text([], "goal(_).") :- !.
term_text(Term, Text) :-
    maplist(lit_text, Term, Ts),
    atomic_list_concat(Ts, ', ', Body),
    format(string(Text), "goal(P) :- ~w.", [Body]).

lit_text(Lit, Text) :-
    lit_term(Lit, T),
    (   mission_literal(T)
    ->  T =.. [F|Args],
        maplist([A, AT]>>format(string(AT), "~q", [A]), Args, ATs),
        atomic_list_concat(['P'|ATs], ', ', ArgText),
        format(string(Text), "~w(~w)", [F, ArgText])
    ;   T = at(DR, DC, L)
    ->  format(string(Text), "at(P, ~d, ~d, ~q)", [DR, DC, L])
    ;   T =.. [F, L, D],
        format(string(Text), "~w(P, ~q, ~d)", [F, L, D])
    ).

                 /*******************************
                 *    RULE AND PAIRS AS TERMS   *
                 *******************************/

%!  goal_rule_terms(+Model, -Terms) is det.
%
%   Model's goal test as a list of conjunctions (one per disjunct), each a list of
%   readable literals near(L, D), within(L, D), none_within(L, D), at(DR, DC, L) in the
%   preference order ([] is the empty conjunction: every percept); `none` when Model has
%   no goal test.
goal_rule_terms(Model, Terms) :-
    (   rule_(Model, Rule)
    ->  maplist(maplist(lit_term), Rule, Terms)
    ;   Terms = none
    ).

%!  set_goal_rule_terms(+Model, +Terms) is det.
%
%   Make Terms (the form goal_rule_terms/2 gives) Model's goal test; `none` removes it.
%   A literal of another form raises `domain_error(goal_literal, Literal)` and changes
%   nothing.
set_goal_rule_terms(Model, Terms) :-
    must_be(atom, Model),
    (   Terms == none
    ->  set_rule(Model, none)
    ;   must_be(list, Terms),
        maplist(must_be(list), Terms),
        forall(( member(T, Terms), member(L, T) ), check_literal(L)),
        maplist([T, Lits]>>(maplist([L, F]>>lit_term(F, L), T, Fs), msort(Fs, Lits)),
                Terms, Rule),
        set_rule(Model, Rule)
    ).

check_literal(L) :-
    (   nonvar(L), goal_literal(L)
    ->  true
    ;   format(string(Msg),
               "literal ~q is not near(L, D), within(L, D), none_within(L, D) or at(DR, DC, L)",
               [L]),
        throw(error(domain_error(goal_literal, L), context(goal:set_goal_rule_terms/2, Msg)))
    ).

%!  goal_literal(@Literal) is semidet.
%
%   Literal is a literal of the goal test's rules: near(L, D), within(L, D),
%   none_within(L, D) or at(DR, DC, L), L a label, D a distance 0..127, DR and DC
%   offsets -127..127.
goal_literal(T) :- mission_literal(T), !.
goal_literal(near(L, D)) :- atom(L), integer(D), between(0, 127, D).
goal_literal(within(L, D)) :- atom(L), integer(D), between(0, 127, D).
goal_literal(none_within(L, D)) :- atom(L), integer(D), between(0, 127, D).
goal_literal(at(DR, DC, L)) :-
    atom(L), integer(DR), integer(DC),
    between(-127, 127, DR), between(-127, 127, DC).

%!  goal_pairs(+Model, -Pairs:list) is det.
%
%   Model's stored pairs as pair(H, W, Reward, Percept) terms (H x W the view they were
%   met in), in the order they were stored.
goal_pairs(Model, Pairs) :-
    findall(pair(H, W, R, P), pair_(Model, _, P, R, H-W, _), Pairs).

%!  set_goal_pairs(+Model, +Pairs:list) is det.
%
%   Replace Model's stored pairs and rule by Pairs (the form goal_pairs/2 gives); the
%   rule is gone until set_goal_rule_terms/2 or induce_goal/2. Model's shape is unchanged.
set_goal_pairs(Model, Pairs) :-
    must_be(list, Pairs),
    forall(member(Pair, Pairs),
           (   Pair = pair(H, W, R, P), integer(H), integer(W), H > 0, W > 0,
               ( R == 0 ; R == 1 ), is_list(P)
           ->  true
           ;   format(string(Msg), "~q is not pair(H, W, Reward, Percept)", [Pair]),
               throw(error(domain_error(goal_pair, Pair), context(goal:set_goal_pairs/2, Msg)))
           )),
    clear_goal(Model),
    forall(member(pair(H, W, R, P), Pairs), add_goal_pair(Model, H, W, P, R, _)).

                 /*******************************
                 *      MISSION FEATURES        *
                 *******************************/

% A model whose vocabulary has attributes named mission_* (lead1/envs/missions.py: the
% slots of a MiniGrid or BabyAI mission) has a goal test that reads its attributes too
% (docs/minigrid.md#missions). Its pairs are stored whole (grid and attributes), and a
% percept has these mission features besides the grid's:
%
%     attr(Name, V)          attribute Name has value V (every attribute: the mission's
%                            slots, carrying, last_action)
%     obj_at(K, DR, DC)      the cell at offset (DR, DC) holds the mission's object K
%     obj_within(K, D)       some cell at distance =< D holds the mission's object K
%     obj_in(K, Name)        attribute Name (not a mission slot: carrying) holds object K
%     obj_near(K1, K2)       a cell holding object K1 is next to one holding object K2
%                            (at most one row and one column apart: MiniGrid's "near")
%
% and a rule's literals are these and their negations no_attr/2, no_obj_at/3,
% no_obj_within/2, no_obj_in/2, no_obj_near/2. The mission's object K is described by the slots
% mission_F (K = 1) and mission_FK (K = 2, 3, ...), F a label feature (label_features.pl:
% type, colour, state): a label holds object K iff it has every feature value the
% description names (a slot `none` names nothing); a mission whose description of K names
% nothing has no object K. So obj_at(1, -1, 0) reads "the cell in front of the agent is
% the mission's object", whatever colour the mission names: a goal learned for "the red
% door" holds at the blue door. Mission features precede the grid's in the preference
% order (they are negative integers), the relations and their negations first, then the
% attributes' values, so that of two rules of one length the one relating the mission to
% the percept is chosen; among the relations a distance (obj_within) precedes an offset
% (obj_at), as the grid's distance literals precede its at literals: "beside the object"
% before "the object on the left" where the pairs do not yet tell the two apart.

mission_base(B) :- B is 1 << 37.
mission_neg_bit(B) :- B is 1 << 33.

%   mission_code(?Neg, ?Kind, ?A, ?XY, ?V, ?F): kinds 0 obj_in, 1 obj_within, 2 obj_at,
%   3 obj_near, 4 attr, 5 twin (the section "Twin features"), each kind's negation right
%   after it; A the object, XY the offset, distance, second object or attribute name's
%   index, V the value's label index
mission_code(Neg, Kind, A, XY, V, F) :-
    integer(F), !,
    mission_base(Base),
    C is F + Base,
    V is C mod 1024, C1 is C // 1024,
    XY is C1 mod 65536, C2 is C1 // 65536,
    A is C2 mod 128, C3 is C2 // 128,
    Neg is C3 mod 2, Kind is C3 // 2.
mission_code(Neg, Kind, A, XY, V, F) :-
    mission_base(Base),
    F is ((((Kind*2 + Neg)*128 + A)*65536 + XY)*1024 + V) - Base.

%!  mission_literal(@Literal) is semidet.
%
%   Literal is a mission literal of the goal test's rules (the section above).
mission_literal(T) :-
    nonvar(T),
    mission_literal_(T).

mission_literal_(attr(N, V)) :- atom(N), atom(V).
mission_literal_(no_attr(N, V)) :- atom(N), atom(V).
mission_literal_(obj_in(K, N)) :- mission_object(K), atom(N).
mission_literal_(no_obj_in(K, N)) :- mission_object(K), atom(N).
mission_literal_(obj_at(K, DR, DC)) :- mission_object(K), mission_offset(DR), mission_offset(DC).
mission_literal_(no_obj_at(K, DR, DC)) :- mission_object(K), mission_offset(DR), mission_offset(DC).
mission_literal_(obj_within(K, D)) :- mission_object(K), integer(D), between(0, 127, D).
mission_literal_(no_obj_within(K, D)) :- mission_object(K), integer(D), between(0, 127, D).
mission_literal_(obj_near(K1, K2)) :- mission_object(K1), mission_object(K2).
mission_literal_(twin(DR, DC)) :- mission_offset(DR), mission_offset(DC).
mission_literal_(no_twin(DR, DC)) :- mission_offset(DR), mission_offset(DC).
mission_literal_(no_obj_near(K1, K2)) :- mission_object(K1), mission_object(K2).

mission_object(K) :- integer(K), between(1, 127, K).
mission_offset(D) :- integer(D), between(-127, 127, D).

%   mission_lit_term(?F, ?T): a mission literal's integer and its term
mission_lit_term(F, T) :-
    integer(F), !,
    mission_code(Neg, Kind, A, XY, V, F),
    mission_term(Kind, A, XY, V, T0),
    (   Neg =:= 1 -> negated(T0, T) ; T = T0 ).
mission_lit_term(F, T) :-
    (   negated(T0, T) -> Neg = 1 ; T0 = T, Neg = 0 ),
    mission_fields(T0, Kind, A, XY, V),
    mission_code(Neg, Kind, A, XY, V, F).

negated(attr(N, V), no_attr(N, V)).
negated(obj_in(K, N), no_obj_in(K, N)).
negated(obj_at(K, DR, DC), no_obj_at(K, DR, DC)).
negated(obj_within(K, D), no_obj_within(K, D)).
negated(obj_near(K1, K2), no_obj_near(K1, K2)).
negated(twin(DR, DC), no_twin(DR, DC)).

mission_term(0, K, NI, _, obj_in(K, N)) :- label_(N, NI).
mission_term(1, K, D, _, obj_within(K, D)).
mission_term(2, K, XY, _, obj_at(K, DR, DC)) :-
    DR is XY // 256 - 128, DC is XY mod 256 - 128.
mission_term(3, K1, K2, _, obj_near(K1, K2)).
mission_term(4, _, NI, VI, attr(N, V)) :- label_(N, NI), label_(V, VI).
mission_term(5, _, XY, _, twin(DR, DC)) :-
    DR is XY // 256 - 128, DC is XY mod 256 - 128.

mission_fields(obj_in(K, N), 0, K, NI, 0) :- label_index(N, NI).
mission_fields(obj_within(K, D), 1, K, D, 0).
mission_fields(obj_at(K, DR, DC), 2, K, XY, 0) :- XY is (DR + 128)*256 + DC + 128.
mission_fields(obj_near(K1, K2), 3, K1, K2, 0).
mission_fields(attr(N, V), 4, 0, NI, VI) :- label_index(N, NI), label_index(V, VI).
mission_fields(twin(DR, DC), 5, 0, XY, 0) :- XY is (DR + 128)*256 + DC + 128.

%   mission_positive(+Lit, -Feature, -Negated): the stored feature a mission literal tests
mission_positive(Lit, F, Neg) :-
    mission_code(N, _, _, _, _, Lit),
    (   N =:= 1
    ->  mission_neg_bit(B), F is Lit - B, Neg = true
    ;   F = Lit, Neg = false
    ).

mission_negation(F, NF) :-
    mission_neg_bit(B),
    NF is F + B.

%   mission_layout(+Model, +H, +W, -Layout): `none` for a model without mission
%   attributes, else mission(N, Attrs, Objects, Targets): N values in a percept, Attrs
%   every attribute as Name-ArgIndex, Objects the mission's objects as K-[Feature-ArgIndex],
%   Targets the attributes that are no mission slot (what obj_in/2 looks in)
mission_layout(Model, H, W, Layout) :-
    (   catch(vocabulary:model_vocabulary(Model, V), _, fail)
    ->  vocab_attributes(V, Ats)
    ;   Ats = []
    ),
    (   layout_(Ats, H, W, L0)
    ->  Layout = L0
    ;   layout(Ats, H, W, L0),
        assertz(layout_(Ats, H, W, L0)),
        Layout = L0
    ).

layout(Ats, H, W, Layout) :-
    (   member(A, Ats), mission_attribute(A)
    ->  G is H*W,
        length(Ats, K),
        N is G + K,
        findall(A1-I, ( nth1(J, Ats, A1), I is G + J ), Attrs),
        findall(Obj-F-I, ( member(A2-I, Attrs), mission_slot(A2, F, Obj) ), Slots),
        findall(Obj, member(Obj-_-_, Slots), Objs0),
        sort(Objs0, Objs),
        findall(Obj-Desc, ( member(Obj, Objs), findall(F-I, member(Obj-F-I, Slots), Desc) ),
                Objects),
        findall(A3-I, ( member(A3-I, Attrs), \+ mission_attribute(A3) ), Targets),
        Layout = mission(N, Attrs, Objects, Targets)
    ;   Layout = none
    ).

mission_attribute(A) :-
    sub_atom(A, 0, _, _, mission_).

%   mission_slot(+Attribute, -Feature, -Object): mission_F describes object 1 by label
%   feature F, mission_FK object K
mission_slot(Name, F, K) :-
    atom_concat(mission_, Rest, Name),
    (   sub_atom(Rest, B, 1, 0, Digit), atom_number(Digit, K0), integer(K0), K0 > 1
    ->  K = K0, sub_atom(Rest, 0, B, _, F)
    ;   K = 1, F = Rest
    ),
    label_feature_names(Fs),
    memberchk(F, Fs).

%   goal_view(+Model, +H, +W, +Percept, -View): what the goal test reads of Percept: the
%   whole percept for a mission model, else its grid part
goal_view(Model, H, W, Percept, View) :-
    (   is_list(Percept),
        mission_layout(Model, H, W, mission(N, _, _, _)),
        length(Percept, N)
    ->  View = Percept
    ;   grid_part(Model, H, W, Percept, View)
    ).

check_view(Model, View, H, W) :-
    (   is_list(View),
        mission_layout(Model, H, W, mission(N, _, _, _)),
        length(View, N)
    ->  (   member(L, View), \+ atom(L)
        ->  format(string(Msg), "a percept value must be a label atom, not ~q", [L]),
            throw(error(type_error(atom, L), context(goal:add_goal_pair/4, Msg)))
        ;   true
        )
    ;   check_percept(View, H, W)
    ).

%   view_features(+Model, +View, +H, +W, -Features): the stored features of a view
view_features(Model, View, H, W, Fs) :-
    G is H*W,
    length(View, Len),
    (   Len > G
    ->  length(Grid, G),
        append(Grid, _, View),
        percept_features(Grid, H, W, GridFs0),
        mission_layout(Model, H, W, Layout),
        mission_features(Layout, View, H, W, MFs),
        append(MFs, GridFs0, Fs0)
    ;   Grid = View,
        percept_features(View, H, W, Fs0)
    ),
    (   twins_(Model)
    ->  twin_features(Grid, H, W, TFs),
        append(TFs, Fs0, Fs1),
        sort(Fs1, Fs)
    ;   Fs = Fs0
    ).

%   twin_features(+Grid, +H, +W, -Features): twin(DR, DC) for each cell whose label
%   exactly one other cell of Grid holds
twin_features(Grid, H, W, Fs) :-
    agent_index(Grid, H, W, A),
    offsets(H, W, A, Offs),
    msort(Grid, Sorted),
    clumped(Sorted, Counts),
    findall(L, member(L-2, Counts), Twice),
    findall(F, ( member(L, Twice),
                 nth1(I, Grid, L1), L1 == L,
                 nth1(I, Offs, AtB-_),
                 lit_decode(AtB, _, _, _, DR, DC, _),
                 mission_lit_term(F, twin(DR, DC)) ),
            Fs0),
    sort(Fs0, Fs).

mission_features(none, _, _, _, []).
mission_features(mission(_, Attrs, Objects, Targets), View, H, W, Fs) :-
    T =.. [p|View],
    G is H*W,
    length(Grid, G), append(Grid, _, View),
    agent_index(Grid, H, W, A),
    offsets(H, W, A, Offs),
    findall(F, ( member(N-I, Attrs), arg(I, T, V),
                 mission_lit_term(F, attr(N, V)) ), AttrFs),
    findall(K-Vals, ( member(K-Desc, Objects), desc_values(Desc, T, Vals), Vals \== [] ),
            Named),
    findall(F, ( member(K-Vals, Named),
                 object_feature(K, Vals, T, Offs, Targets, H, W, F) ), ObjFs),
    findall(F, ( member(K1-V1, Named), member(K2-V2, Named), K1 \== K2,
                 objects_near(V1, V2, T, Offs),
                 mission_lit_term(F, obj_near(K1, K2)) ), NearFs),
    append([AttrFs, ObjFs, NearFs], Fs0),
    sort(Fs0, Fs).

%   objects_near(+Vals1, +Vals2, +T, +Offs): a cell holding object Vals1 and another
%   holding Vals2 at most one row and one column apart
objects_near(V1, V2, T, Offs) :-
    nth1(I, Offs, AtB1-_), arg(I, T, L1), object_label(V1, L1),
    lit_decode(AtB1, _, _, _, R1, C1, _),
    nth1(J, Offs, AtB2-_), J \== I, arg(J, T, L2), object_label(V2, L2),
    lit_decode(AtB2, _, _, _, R2, C2, _),
    abs(R1 - R2) =< 1, abs(C1 - C2) =< 1,
    !.

object_feature(K, Vals, T, _, Targets, _, _, F) :-
    member(N-I, Targets), arg(I, T, L), object_label(Vals, L),
    mission_lit_term(F, obj_in(K, N)).
object_feature(K, Vals, T, Offs, _, _, _, F) :-
    nth1(I, Offs, AtB-_), arg(I, T, L), object_label(Vals, L),
    lit_decode(AtB, _, _, _, DR, DC, _),
    mission_lit_term(F, obj_at(K, DR, DC)).
object_feature(K, Vals, T, Offs, _, H, W, F) :-
    aggregate_all(min(D), ( nth1(I, Offs, AtB-_), arg(I, T, L), object_label(Vals, L),
                            lit_decode(AtB, _, D, _, _, _, _) ), Min),
    MaxD is H // 2 + W // 2,
    between(Min, MaxD, D),
    mission_lit_term(F, obj_within(K, D)).

%!  mission_reference(+Model, +Percept:list, -Place) is det.
%
%   Where Percept has the object a mission's reward is placed by: the second object
%   where the mission names two ("put the blue key near the grey ball": the ball),
%   else the first. MiniGrid's GoToObject and PutNear and BabyAI's `go to` and `put
%   next to` reward a cell beside where that object was *placed* when the episode
%   began, not where it is (docs/minigrid.md#missions), so once the agent has carried
%   it or it has gone from the view (a box toggled vanishes), an episode's rewards are
%   on state the percept does not show. Place is `carried` where an attribute that is
%   no mission slot (`carrying`, `last_carrying`) holds a label of every feature the
%   mission names of it, else `cells(N)`, N the grid cells that do; `none` where Model
%   has no mission slots or the mission names no object (every slot `none`).
mission_reference(Model, Percept, Place) :-
    goal_model_shape(Model, H, W),
    mission_layout(Model, H, W, Layout),
    (   Layout = mission(N, _, Objects, Targets),
        length(Percept, N),
        T =.. [p|Percept],
        findall(K-Vals, ( member(K-Desc, Objects), desc_values(Desc, T, Vals),
                          Vals \== [] ),
                Named),
        last(Named, _-Vals)
    ->  (   member(_-I, Targets), arg(I, T, L), object_label(Vals, L)
        ->  Place = carried
        ;   G is H*W,
            aggregate_all(count, ( between(1, G, I), arg(I, T, L), object_label(Vals, L) ),
                          Count),
            Place = cells(Count)
        )
    ;   Place = none
    ).

%!  mission_key_spec(+Model, +Cells, +Ring, -Spec) is semidet.
%
%   Spec reads a neighbourhood's values at Cells (percept indices, 1-based; the
%   mission's slots among them, and the cells Ring) as mission_key/3 does; fails where
%   Model's percept has no mission slots, or Cells none of them.
mission_key_spec(Model, Cells, Ring, key(Labels, Objects, RingPos)) :-
    vocabulary:model_vocabulary(Model, V),
    vocabulary:vocab_height(V, H), vocabulary:vocab_width(V, W),
    mission_layout(Model, H, W, mission(_, _, Objects0, _)),
    findall(K-Desc, ( member(K-Desc0, Objects0),
                      findall(F-P, ( member(F-I, Desc0), nth1(P, Cells, I) ), Desc),
                      Desc \== [] ),
            Objects),
    Objects \== [],
    findall(I, ( member(_-Desc1, Objects0), member(_-I, Desc1) ), Slots),
    findall(P, ( nth1(P, Cells, I), memberchk(I, Ring) ), RingPos),
    findall(P, ( nth1(P, Cells, I), \+ memberchk(I, Slots), \+ memberchk(I, Ring) ),
            Labels).

%!  mission_key(+Spec, +Values, -Key) is det.
%
%   Key is a neighbourhood's Values (at mission_key_spec/4's Cells) with the mission's
%   slots replaced by what the mission says of the other values: their labels, then for
%   each the ordered list of the mission's objects it holds (object_label/2), then the
%   ordered list of the objects the Ring cells hold (their labels are not in the key).
%   "go to the red door" facing door_red_closed and "go to the blue door" facing
%   door_blue_closed are one key, [door_blue_closed, [1]] and [door_red_closed, [1]]
%   beside it, where the slots' words would make every mission a key of its own; with
%   the cells around the agent as Ring, `done` with the mission's object beside the
%   agent is one try, wherever it lies (GoToObject rewards it).
mission_key(key(Labels, Objects, RingPos), Vals, Key) :-
    T =.. [v|Vals],
    findall(L, ( member(P, Labels), arg(P, T, L) ), Ls),
    findall(K-KVals, ( member(K-Desc, Objects), desc_values(Desc, T, KVals),
                       KVals \== [] ),
            Named),
    findall(Ks, ( member(L, Ls),
                  findall(K, ( member(K-KVals, Named), object_label(KVals, L) ), Ks) ),
            Rels),
    findall(K, ( member(P, RingPos), arg(P, T, L), member(K-KVals, Named),
                 object_label(KVals, L) ),
            Near0),
    sort(Near0, Near),
    append(Ls, Rels, Key0),
    append(Key0, [Near], Key).

%   desc_values(+Desc, +T, -Values): the feature values object K's slots name in T
desc_values(Desc, T, Vals) :-
    findall(F-V, ( member(F-I, Desc), arg(I, T, V), V \== none ), Vals).

%   object_label(+Values, +Label): Label has every feature value of Values
object_label(Vals, L) :-
    forall(member(F-V, Vals), label_feature(L, F, V)).

%   mission_compile(+Literal, +Layout, +Cells, -Check): a mission literal as a check
%   on the percept term (Cells: I-DR-DC-D of every grid cell)
mission_compile(T, Layout, Cells, C) :-
    (   negated(T0, T)
    ->  mission_compile_(T0, Layout, Cells, C0),
        C = not(C0)
    ;   mission_compile_(T, Layout, Cells, C)
    ).

mission_compile_(twin(DR, DC), _, Cells, C) :- !,
    findall(I, member(I-DR-DC-_, Cells), Is),
    length(Cells, N),
    C = twin(Is, N).
mission_compile_(_, none, _, false) :- !.
mission_compile_(attr(N, V), mission(_, Attrs, _, _), _, C) :- !,
    ( memberchk(N-I, Attrs) -> C = attr(I, V) ; C = false ).
mission_compile_(obj_in(K, N), mission(_, _, Objects, Targets), _, C) :- !,
    (   memberchk(K-Desc, Objects), memberchk(N-I, Targets)
    ->  C = obj(Desc, [I])
    ;   C = false
    ).
mission_compile_(obj_at(K, DR, DC), mission(_, _, Objects, _), Cells, C) :- !,
    (   memberchk(K-Desc, Objects)
    ->  findall(I, member(I-DR-DC-_, Cells), Is), C = obj(Desc, Is)
    ;   C = false
    ).
mission_compile_(obj_within(K, D), mission(_, _, Objects, _), Cells, C) :- !,
    (   memberchk(K-Desc, Objects)
    ->  findall(I, ( member(I-_-_-D1, Cells), D1 =< D ), Is), C = obj(Desc, Is)
    ;   C = false
    ).
mission_compile_(obj_near(K1, K2), mission(_, _, Objects, _), Cells, C) :-
    (   memberchk(K1-Desc1, Objects), memberchk(K2-Desc2, Objects)
    ->  findall(I-DR-DC, member(I-DR-DC-_, Cells), Is),
        C = near(Desc1, Desc2, Is)
    ;   C = false
    ).

mission_check_holds(attr(I, V), T) :-
    arg(I, T, V).
mission_check_holds(obj(Desc, Is), T) :-
    desc_values(Desc, T, Vals),
    Vals \== [],
    member(I, Is), arg(I, T, L), object_label(Vals, L),
    !.
mission_check_holds(near(Desc1, Desc2, Is), T) :-
    desc_values(Desc1, T, Vals1), Vals1 \== [],
    desc_values(Desc2, T, Vals2), Vals2 \== [],
    member(I-R1-C1, Is), arg(I, T, L1), object_label(Vals1, L1),
    member(J-R2-C2, Is), J \== I, abs(R1 - R2) =< 1, abs(C1 - C2) =< 1,
    arg(J, T, L2), object_label(Vals2, L2),
    !.
mission_check_holds(twin(Is, N), T) :-
    member(I, Is), arg(I, T, L),
    twin_label(N, T, L, 0),
    !.
mission_check_holds(not(C), T) :-
    \+ mission_check_holds(C, T).

%   twin_label(+J, +T, +L, +Count0) is semidet: exactly two of T's first J arguments
%   are L, Count0 of them counted already (counted down from J; stops at a third)
twin_label(0, _, _, C) :- !,
    C =:= 2.
twin_label(J, T, L, C0) :-
    arg(J, T, X),
    (   X == L
    ->  C is C0 + 1, C =< 2
    ;   C = C0
    ),
    J1 is J - 1,
    twin_label(J1, T, L, C).

                 /*******************************
                 *   A REWARD THAT CONTRADICTS  *
                 *******************************/

%   contradiction_message(+Model, +Hash, +View, +Percept, +H, +W, +R0, +R, -Msg): what to
%   say when View, stored with reward R0, comes again with reward R (Percept the whole
%   percept it came in): in labels, what the goal test reads, what differs outside it
contradiction_message(Model, Hash, View, Percept, H, W, R0, R, Msg) :-
    G is H*W,
    length(View, Len),
    (   catch(vocabulary:model_vocabulary(Model, V), _, fail)
    ->  vocab_attributes(V, Ats)
    ;   Ats = []
    ),
    (   Len > G
    ->  atomic_list_concat(Ats, ', ', AtsText),
        format(string(Reads), "its ~d grid cells and its attributes ~w", [G, AtsText])
    ;   format(string(Reads), "its ~d grid cells", [G])
    ),
    (   tail_(Model, Hash, OldTail), append(View, NewTail, Percept),
        length(OldTail, TL), length(NewTail, TL), length(Ats, TL),
        findall(D, ( nth1(J, OldTail, X), nth1(J, NewTail, Y), X \== Y, nth1(J, Ats, N),
                     format(string(D), "~w: ~w then ~w", [N, X, Y]) ), Ds),
        Ds \== []
    ->  atomic_list_concat(Ds, '; ', DT),
        format(string(Diff), "; the two percepts differ only where the test does not look (~w)", [DT])
    ;   Diff = ""
    ),
    length(Grid, G), append(Grid, Rest, View),
    agent_index(Grid, H, W, A),
    AR is A // W + 1, AC is A mod W + 1,
    nth0(A, Grid, Here),
    (   A >= W -> Up is A - W, nth0(Up, Grid, Front) ; Front = outside ),
    (   ( Rest == [] ; \+ ( length(Rest, RL), length(Ats, RL) ) )
    ->  AttrText = ""
    ;   findall(S, ( nth1(J, Ats, N), nth1(J, Rest, X), format(string(S), "~w ~w", [N, X]) ), Ss),
        atomic_list_concat(Ss, ', ', ST),
        format(string(AttrText), "; attributes: ~w", [ST])
    ),
    format(string(Msg),
           "contradictory rewards: a percept given reward ~d before is given reward ~d now, and the test reads the same in both (~w)~w; so the reward depends on something the percept does not show (the agent's cell, row ~d col ~d, shows ~w, the cell above it ~w~w)",
           [R0, R, Reads, Diff, AR, AC, Here, Front, AttrText]).

:- multifile prolog:error_message//1.
prolog:error_message(lead1_reward_contradiction(Msg)) -->
    [ '~w'-[Msg] ].

%!  mission_support_clause(?Clause) is nondet.
%
%   The clauses a model file needs for the mission literals of its goal/1 or fail/1
%   clauses (rules.pl writes them after goal.pl's other support clauses when a rule uses
%   a mission literal): they read the file's shape/2 and attributes/1 and the label
%   features of label_features.pl.
mission_support_clause((attr(P, N, V) :- goal_attribute(P, N, V))).
mission_support_clause((no_attr(P, N, V) :- \+ attr(P, N, V))).
mission_support_clause((obj_in(P, K, N) :-
                            goal_attribute(P, N, L),
                            \+ sub_atom(N, 0, _, _, mission_),
                            goal_object(P, K, L))).
mission_support_clause((no_obj_in(P, K, N) :- \+ obj_in(P, K, N))).
mission_support_clause((obj_at(P, K, DR, DC) :-
                            goal_cell(P, DR1, DC1, _, L), DR1 =:= DR, DC1 =:= DC,
                            goal_object(P, K, L), !)).
mission_support_clause((no_obj_at(P, K, DR, DC) :- \+ obj_at(P, K, DR, DC))).
mission_support_clause((obj_within(P, K, D) :-
                            goal_cell(P, _, _, D1, L), D1 =< D,
                            goal_object(P, K, L), !)).
mission_support_clause((no_obj_within(P, K, D) :- \+ obj_within(P, K, D))).
mission_support_clause((obj_near(P, K1, K2) :-
                            goal_cell(P, R1, C1, _, L1), goal_object(P, K1, L1),
                            goal_cell(P, R2, C2, _, L2), R2-C2 \== R1-C1,
                            abs(R1 - R2) =< 1, abs(C1 - C2) =< 1,
                            goal_object(P, K2, L2), !)).
mission_support_clause((no_obj_near(P, K1, K2) :- \+ obj_near(P, K1, K2))).
mission_support_clause((twin(P, DR, DC) :-
                            goal_cell(P, DR1, DC1, _, L), DR1 =:= DR, DC1 =:= DC, !,
                            aggregate_all(count, goal_cell(P, _, _, _, L), 2))).
mission_support_clause((no_twin(P, DR, DC) :- \+ twin(P, DR, DC))).
mission_support_clause((goal_attribute(P, N, V) :-
                            shape(H, W), attributes(As),
                            nth1(J, As, N), I is H*W + J, nth1(I, P, V))).
mission_support_clause((goal_object(P, K, L) :-
                            findall(F-V, ( goal_attribute(P, N, V), V \== none,
                                           goal_mission_slot(N, F, K) ), Vs),
                            Vs \== [],
                            forall(member(F-V, Vs), goal_label_feature(L, F, V)))).
mission_support_clause((goal_mission_slot(N, F, K) :-
                            atom_concat(mission_, R, N),
                            (   sub_atom(R, B, 1, 0, D), atom_number(D, K0), integer(K0), K0 > 1
                            ->  K = K0, sub_atom(R, 0, B, _, F)
                            ;   K = 1, F = R
                            ),
                            memberchk(F, [type, colour, state]))).
mission_support_clause((goal_label_feature(L, F, V) :-
                            atomic_list_concat(Ps, '_', L),
                            nth1(I, [type, colour, state], F), nth1(I, Ps, V), V \== '')).
