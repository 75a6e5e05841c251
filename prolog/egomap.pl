/*  LEAD1 on a partial view: placing each view in the agent's own egocentric map.
*/
:- module(egomap,
          [ egomap_place/8,             % +S, +Map, +Pred, +View, +Carry, +Turn, -Result, -How
            egomap_place/9,             % +S, +Map, +Pred, +View, +Carry, +Turn, +Solid, -Result, -How
            egomap_motion/4,            % +S, +Motion, +Cells, -Moved
            egomap_window/2             % +S, -Window
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(error)).

/** <module> The egocentric map of an agent that sees a 7 x 7 partial view

MiniGrid's own observation is a 7 x 7 view ahead of the agent (the agent at the middle of
its bottom row, facing up; cells walls hide are `unseen`). The agent's percept is instead
an S x S *map*, egocentric too (the agent at its centre, facing up), into which every
view is placed; cells never seen are `unseen`, cells out of view keep what was last seen
there. The map is the agent's own: nothing of the world's state is used to build it.

After an action the agent has moved rigidly in one of four ways (the *motions*): `stay`
(blocked, or an action that does not move it), `left`, `right` (a quarter turn) or
`forward` (one cell ahead). Which one is decided, in this order:

  1. by the model's prediction (its own learned laws of motion, the map it anticipated
     for the action): a prediction whose known cells agree with exactly one motion's
     outcome, when that motion's old cells also agree with the new view (how=predicted);
  2. otherwise by the new view: among the motions that agree with the observed change of
     direction (the observation's `direction`), the one whose moved map disagrees with the
     fewest cells the new view shows (for `stay` the cell ahead excluded: toggle, pickup
     and drop change it; after a move or a turn the cell ahead is one the action could
     not change), ties broken first by whether the motion needs the world changed (`stay`
     with the cell ahead shown otherwise than the map had it: a rigid motion that
     explains the view without a change is preferred; a change of what the agent
     carries is the other way round: a pick-up or a drop, an action on the cell ahead
     that moves nothing, so it explains `stay`'s changed cell ahead and is a change no
     move explains), then by the prediction's
     disagreements, then in the order stay, forward, left, right (how=view;
     how=overruled when the prediction had singled out another motion, which the view
     contradicts). The change comes before the prediction because a young model's
     prediction can confirm its own mistake: a step onto MiniGrid's goal in a corner of
     the room shows, beside walls and a uniform floor, the same view as a blocked step
     but for the cell ahead; placed as blocked once, the step teaches the laws that
     stepping onto the goal is blocked, and their prediction then places every later
     such step the same way (DoorKey-8x8 on the native view: the agent's own cell lost
     its every tree to the contradictions, and the agent turned on the spot).

The new map is the moved map with the view written over its window (the 7 x 7 cells
ahead of the centre, clipped to the map), cells the view shows `unseen` (hidden) and the
agent's own cell (MiniGrid shows there what it carries) keeping what the map had. The
*target* is what the agent's laws can predict: the moved map with the view written only
over cells the map already knew, so that a cell seen for the first time is a discovery,
not a transition to learn (its cell stays `unseen` in the target).

Assumptions: a deterministic world in which only the agent changes anything, and only the
cell ahead of it (what it carries changing only with that cell, by an action that does
not move it: MiniGrid's pickup and drop); a grid in which the agent moves by these four
rigid motions (which action does which is the model's to learn), never into a cell of
the Solid labels (egomap_place/9: MiniGrid's walls and closed doors).
*/

:- det(egomap_place/8).
:- det(egomap_place/9).
:- det(egomap_motion/4).
:- det(egomap_window/2).

%   MiniGrid's view: 7 x 7, the agent at row 6 (0-based, the nearest), column 3.
view_side(7).

%!  egomap_place(+S, +Map, +Pred, +View, +Carry, +Turn, -Result:dict, -How) is det.
%
%   Place View (the 49 labels of a 7 x 7 view, row by row, farthest row first) in Map (the
%   S*S labels of the old map, row by row, or the old map as Result gave it, what the
%   agent carried then appended; [] at an epoch's start: every cell `unseen`).
%   Pred is the model's anticipated next map (S*S + 1 values, the atom `unknown` where it
%   has no prediction; [] for none). Carry is what the agent carries now (the map's one
%   attribute). Turn is the observed change of direction, 0..3 quarter turns clockwise
%   (-1: unknown). Result is `_{map:NewMap, target:Target, motion:Motion}`, both maps
%   with Carry appended; How is `first`, `predicted`, `view` or `overruled`.
egomap_place(S, Map, Pred, View, Carry, Turn, Result, How) :-
    egomap_place(S, Map, Pred, View, Carry, Turn, [], Result, How).

%!  egomap_place(+S, +Map, +Pred, +View, +Carry, +Turn, +Solid, -Result:dict, -How) is det.
%
%   As egomap_place/8, where the agent cannot step into a cell of the Solid labels
%   (MiniGrid's walls and closed doors): `forward` is no candidate while the old map
%   shows one ahead of the agent. Where the agent faces a wall with walls either side
%   (a one-cell corridor's end), a step into the wall and a blocked step show the same
%   view (the cells behind the wall stay hidden, the agent's own cell is what it
%   carries), and a young model's prediction that `forward` moves the agent placed it
%   as a move: the map then had the agent inside the wall (DoorKey-8x8 native, seed
%   8302: from episode 3 on, `forward` into the wall to the step limit).
egomap_place(S, [], _, View, Carry, _, _, Result, How) =>
    must_be(positive_integer, S),
    N is S*S,
    length(Blank, N),
    maplist(=(unseen), Blank),
    overlay(S, Blank, View, New, _),
    append(New, [Carry], NewP),
    Result = _{map:NewP, target:NewP, motion:stay},
    How = first.
egomap_place(S, Map0, Pred, View, Carry, Turn, Solid, Result, How) =>
    must_be(positive_integer, S),
    must_be(list(atom), Solid),
    old_carry(S, Map0, Map, Carried),
    (   ahead_cell(S, Map, Ahead), memberchk(Ahead, Solid)
    ->  Motions = [stay, left, right]
    ;   Motions = [stay, forward, left, right]
    ),
    (   Carried \== unknown, Carried \== Carry -> CarryChanged = true
    ;   CarryChanged = false
    ),
    maplist(candidate(S, Map, View, Carry, CarryChanged), Motions, Cands),
    (   Pred == []
    ->  PredFit = none
    ;   maplist(pred_conflicts(Pred), Cands, PCs),
        pairs_keys_values(Scored, PCs, Motions),
        include([0-_]>>true, Scored, Zero),
        (   Zero = [0-M] -> PredFit = M ; PredFit = none )
    ),
    (   PredFit \== none,
        memberchk(c(PredFit, _, _, _, 0, _), Cands),
        turn_agrees(PredFit, Turn)
    ->  Motion = PredFit, How = predicted
    ;   include(cand_turn_agrees(Turn), Cands, Agreeing0),
        (   Agreeing0 == [] -> Agreeing = Cands ; Agreeing = Agreeing0 ),
        best_by_view(Agreeing, Pred, Motion),
        (   PredFit \== none, PredFit \== Motion -> How = overruled ; How = view )
    ),
    memberchk(c(Motion, New, Target, _, _, _), Cands),
    Result = _{map:New, target:Target, motion:Motion}.

%   ahead_cell(+S, +Map, -Label): the map's cell ahead of the agent (the one above the
%   centre)
ahead_cell(S, Map, Label) :-
    H is S // 2,
    I is (H - 1)*S + H,
    nth0(I, Map, Label).

%   old_carry(+S, +Map0, -Map, -Carried): Map0's S*S cells, and what the agent carried
%   before the action (Map0's last value where it has S*S + 1), else `unknown`
old_carry(S, Map0, Map, Carried) :-
    length(Map0, Len),
    (   Len =:= S*S + 1
    ->  once(append(Map, [Carried], Map0))
    ;   Map = Map0, Carried = unknown
    ).

%   candidate(+S, +Map, +View, +Carry, +CarryChanged, +Motion,
%             -c(Motion, New, Target, Moved, ViewConflicts, Changed))
%
%   CarryChanged is true where what the agent carries changed: a pick-up or a drop, which
%   explains `stay`'s changed cell ahead and which no move explains. DoorKey-16x16 on the
%   native view (seed 8300): the pick-up of the key ahead in a uniform room shows the
%   same view as a step onto the key's cell (the carried key shown in the agent's own
%   cell), and the step, "no change needed", was placed; the map was one row off from
%   then on, and the agent turned on the spot for the rest of the episode.
candidate(S, Map, View, Carry, CarryChanged, Motion,
          c(Motion, NewP, TargetP, Moved, VC, Changed)) :-
    egomap_motion(S, Motion, Map, Moved),
    overlay(S, Moved, View, New, Target),
    view_conflicts(S, Motion, Moved, View, VC, Changed0),
    carry_changed(CarryChanged, Motion, Changed0, Changed),
    append(New, [Carry], NewP),
    append(Target, [Carry], TargetP).

%   carry_changed(+CarryChanged, +Motion, +Changed0, -Changed): Motion's "needs the
%   world changed" (view_conflicts/6's Changed0) where what the agent carries changed:
%   `stay` needs nothing more (the pick-up or drop changed the cell ahead), a move
%   leaves the change unexplained
carry_changed(false, _, C0, C) => C = C0.
carry_changed(true, stay, _, C) => C = 0.
carry_changed(true, _, _, C) => C = 1.

%!  egomap_motion(+S, +Motion, +Cells:list, -Moved:list) is det.
%
%   The S x S map Cells (row by row, the agent at the centre facing up) after Motion:
%   `stay`, `left`/`right` (the agent turned a quarter), `forward` (one cell ahead).
%   Cells moved in from beyond the map are `unseen`.
egomap_motion(_, stay, Cells, Moved) => Moved = Cells.
egomap_motion(S, Motion, Cells, Moved) =>
    must_be(oneof([forward, left, right]), Motion),
    H is S // 2,
    Old =.. [m|Cells],
    N is S*S - 1,
    numlist(0, N, Is),
    maplist(moved_cell(S, H, Motion, Old), Is, Moved).

moved_cell(S, H, Motion, Old, I, V) :-
    R is I // S, C is I mod S,
    A1 is H - R, B1 is C - H,               % ahead, right of the agent after the motion
    source(Motion, A1, B1, A0, B0),         % ... and before it
    R0 is H - A0, C0 is H + B0,
    (   R0 >= 0, R0 < S, C0 >= 0, C0 < S
    ->  J is R0*S + C0 + 1, arg(J, Old, V)
    ;   V = unseen
    ).

%   source(+Motion, +AheadAfter, +RightAfter, -AheadBefore, -RightBefore)
source(forward, A1, B1, A0, B1) :- A0 is A1 + 1.
source(left, A1, B1, B1, B0) :- B0 is -A1.      % what was on the left is now ahead
source(right, A1, B1, A0, A1) :- A0 is -B1.     % what was on the right is now ahead

%   view_cell(+S, +VI, -MapIndex): the 0-based map index of view cell VI (0..48), or
%   fails where the view's cell lies beyond the map. The agent's own cell is skipped.
view_cell(S, VI, MI) :-
    view_side(V),
    VR is VI // V, VC is VI mod V,
    \+ (VR =:= V - 1, VC =:= V // 2),
    H is S // 2,
    R is H - (V - 1 - VR), C is H + VC - V // 2,
    R >= 0, R < S, C >= 0, C < S,
    MI is R*S + C.

%!  egomap_window(+S, -Window:list) is det.
%
%   The 49 cells of MiniGrid's 7 x 7 view in an S x S map (row by row, the farthest row
%   first; the agent's own cell, row 6 column 3, the map's centre) as 1-based map
%   indices, 0 where the view's cell lies beyond the map. What the planner's frontier
%   reads (plan.pl, frontier_score/4).
egomap_window(S, Window) :-
    must_be(positive_integer, S),
    view_side(V),
    N is V*V - 1,
    H is S // 2,
    findall(Cell,
            (   between(0, N, VI),
                (   view_cell(S, VI, MI) -> Cell is MI + 1
                ;   VI =:= (V - 1)*V + V // 2 -> Cell is H*S + H + 1
                ;   Cell = 0
                ) ),
            Window).

%   overlay(+S, +Moved, +View, -New, -Target): write View over Moved (New: every shown
%   cell; Target: only cells Moved knew)
overlay(S, Moved, View, New, Target) :-
    M =.. [m|Moved],
    functor(M, _, N),
    functor(NT, m, N), functor(TT, m, N),
    numlist(1, N, Js),
    forall(member(J, Js), (arg(J, M, X), nb_setarg(J, NT, X), nb_setarg(J, TT, X))),
    foldl(write_view(S, M, NT, TT), View, 0, _),
    NT =.. [_|New], TT =.. [_|Target].

write_view(S, M, NT, TT, L, VI, VI1) :-
    VI1 is VI + 1,
    (   L \== unseen, view_cell(S, VI, MI)
    ->  J is MI + 1,
        nb_setarg(J, NT, L),
        (   arg(J, M, Old), Old \== unseen -> nb_setarg(J, TT, L) ; true )
    ;   true
    ).

%   view_conflicts(+S, +Motion, +Moved, +View, -N, -Changed): N the cells the view shows
%   that the moved map knew otherwise, Changed 1 if the motion needs the world changed
%   (0 otherwise): under `stay` the cell ahead is left out of N (the agent's actions
%   change it) and is Changed where the view shows it otherwise
view_conflicts(S, Motion, Moved, View, N, Changed) :-
    M =.. [m|Moved],
    view_side(V),
    (   Motion == stay -> Ahead is (V - 2) * V + V // 2 ; Ahead = -1 ),
    foldl(view_conflict(S, M, Ahead), View, 0-0-0, _-N-Changed).

view_conflict(S, M, Ahead, L, VI-N0-C0, VI1-N-C) :-
    VI1 is VI + 1,
    (   L \== unseen, view_cell(S, VI, MI),
        J is MI + 1, arg(J, M, Old), Old \== unseen, Old \== L
    ->  (   VI =:= Ahead -> N = N0, C = 1 ; N is N0 + 1, C = C0 )
    ;   N = N0, C = C0
    ).

%   pred_conflicts(+Pred, +Cand, -N): known predicted cells the candidate's target
%   contradicts (the attribute included)
pred_conflicts(Pred, c(_, _, Target, _, _, _), N) :-
    foldl(pred_conflict, Pred, Target, 0, N).

pred_conflict(P, T, N0, N) :-
    (   P \== unknown, P \== T -> N is N0 + 1 ; N = N0 ).

%   turn_agrees(+Motion, +Turn): Motion's quarter turns equal the observed ones
turn_agrees(_, -1) :- !.
turn_agrees(Motion, Turn) :-
    motion_turn(Motion, T),
    T =:= Turn.

motion_turn(stay, 0).
motion_turn(forward, 0).
motion_turn(left, 3).
motion_turn(right, 1).

cand_turn_agrees(Turn, c(M, _, _, _, _, _)) :- turn_agrees(M, Turn).

%   best_by_view(+Cands, +Pred, -Motion): fewest view conflicts, then no change of the
%   world needed, then fewest prediction conflicts, then the candidates' order
best_by_view(Cands, Pred, Motion) :-
    foldl(rank(Pred), Cands, Keyed, 0, _),
    keysort(Keyed, [_-Motion|_]).

rank(Pred, C, k(VC, Changed, PC, I)-M, I, I1) :-
    C = c(M, _, _, _, VC, Changed),
    I1 is I + 1,
    (   Pred == [] -> PC = 0 ; pred_conflicts(Pred, C, PC) ).
