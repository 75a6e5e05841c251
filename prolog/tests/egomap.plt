:- use_module('../egomap').

%   A 9 x 9 map (the agent at the centre, index 40) is the smallest in which a 7 x 7 view
%   lies partly beyond the map's edge; views are 49 labels, farthest row first.

blank(N, L) :- length(L, N), maplist(=(unseen), L).

%   view(+Row4, +Row5, -View): a view whose rows 4 and 5 (two ahead, one ahead: 7 cells
%   each) are all Row4 and all Row5, the rest hidden
view(Row4, Row5, View) :-
    findall(L, (between(0, 48, I), view_label(I, Row4, Row5, L)), View).

view_label(I, Row4, Row5, L) :-
    R is I // 7,
    (   R =:= 4 -> L = Row4 ; R =:= 5 -> L = Row5 ; L = unseen ).

%   set(+I, +X, +List, -List1): List with X at 0-based I
set(I, X, L, L1) :-
    once(nth0(I, L, _, Rest)),
    once(nth0(I, L1, X, Rest)).

%   rows_view(+Rows, -View): a view from its rows 4, 5 and 6 (Rows, 7 labels each, two
%   ahead, one ahead, the agent's), the rest hidden
rows_view(Rows, View) :-
    length(Hidden, 28), maplist(=(unseen), Hidden),
    append([Hidden|Rows], View).

:- begin_tests(egomap).

test(motions_of_a_3x3_map) :-
    Cells = [a,b,c,d,e,f,g,h,i],
    egomap_motion(3, forward, Cells, F),
    egomap_motion(3, left, Cells, L),
    egomap_motion(3, right, Cells, R),
    egomap_motion(3, stay, Cells, S),
    F == [unseen,unseen,unseen,a,b,c,d,e,f],
    L == [g,d,a,h,e,b,i,f,c],                  % what was on the left is ahead
    R == [c,f,i,b,e,h,a,d,g],
    S == Cells.

test(four_quarter_turns_are_the_identity) :-
    numlist(1, 25, Cells),
    foldl([_, M0, M]>>egomap_motion(5, left, M0, M), [1,2,3,4], Cells, Back),
    Back == Cells.

test(first_view_placed_ahead_of_the_centre_agent_cell_untouched) :-
    view(wall, empty, V),
    egomap_place(9, [], [], V, nothing, -1, R, How),
    How == first,
    nth0(31, R.map, empty),                    % row 3, col 4: ahead of the centre
    nth0(22, R.map, wall),
    nth0(40, R.map, unseen),
    last(R.map, nothing).

test(view_decides_a_step_forward) :-
    view(wall, empty, V0),
    egomap_place(9, [], [], V0, nothing, -1, R0, _),
    once(append(M0, [_], R0.map)),
    view(unseen, wall, V1),                    % after the step: the wall is nearer
    egomap_place(9, M0, [], V1, nothing, 0, R1, How),
    How == view,
    R1.motion == forward,
    nth0(40, R1.map, empty),                   % the agent stands where it looked
    nth0(31, R1.map, wall).

test(a_prediction_decides_and_a_new_cell_is_not_a_target) :-
    view(wall, empty, V0),
    egomap_place(9, [], [], V0, nothing, -1, R0, _),
    once(append(M0, [_], R0.map)),
    egomap_motion(9, stay, M0, Moved),
    append(Moved, [nothing], Pred),            % the model: blocked, nothing changes
    set(17, lava, V0, V1),                     % a cell seen for the first time
    egomap_place(9, M0, Pred, V1, nothing, 0, R1, How),
    How == predicted,
    R1.motion == stay,
    nth0(4, R1.map, lava),
    nth0(4, R1.target, unseen).

test(a_wrong_prediction_gives_way_to_the_view) :-
    view(wall, empty, V0),
    egomap_place(9, [], [], V0, nothing, -1, R0, _),
    once(append(M0, [_], R0.map)),
    egomap_motion(9, forward, M0, Moved),
    append(Moved, [nothing], Pred),            % the model says the step succeeds
    view(wall, empty, V1),                     % but the view is unchanged: blocked
    egomap_place(9, M0, Pred, V1, nothing, 0, R1, How),
    R1.motion == stay,
    How == view.

test(a_step_onto_the_goal_at_a_corridors_end_is_a_step) :-
    % in a corridor one cell wide that ends in a wall, the step onto the goal ahead shows
    % what a blocked step would, walls either side, but for the cell ahead: the goal
    % under the agent explains the view with nothing changed, a blocked step only if the
    % goal had become a wall
    rows_view([[unseen,unseen,wall,wall,wall,unseen,unseen],
               [unseen,unseen,wall,goal,wall,unseen,unseen],
               [unseen,unseen,wall,agent,wall,unseen,unseen]], V0),
    egomap_place(9, [], [], V0, nothing, -1, R0, _),
    once(append(M0, [_], R0.map)),
    rows_view([[unseen,unseen,unseen,unseen,unseen,unseen,unseen],
               [unseen,unseen,wall,wall,wall,unseen,unseen],
               [unseen,unseen,wall,agent,wall,unseen,unseen]], V1),
    egomap_place(9, M0, [], V1, nothing, 0, R1, How),
    How == view,
    R1.motion == forward,
    nth0(40, R1.map, goal).

test(a_pick_up_in_a_uniform_room_is_no_step) :-
    % the key ahead picked up in a room of bare floor: the new view is the old one but for
    % the cell ahead, now floor, and the agent's own cell, which shows the key carried; a
    % step onto the key's cell explains that view with nothing changed, but not that the
    % agent now carries something, which only an action on the cell ahead does
    findall(L, ( between(0, 48, I),
                 ( I =:= 38 -> L = key_yellow ; I =:= 45 -> L = nothing ; L = empty ) ),
            V0),
    egomap_place(9, [], [], V0, nothing, -1, R0, _),
    findall(L, ( between(0, 48, I), ( I =:= 45 -> L = key_yellow ; L = empty ) ), V1),
    egomap_place(9, R0.map, [], V1, key_yellow, 0, R1, How),
    How == view,
    R1.motion == stay,
    nth0(31, R1.map, empty),
    last(R1.map, key_yellow),
    once(append(M0, [_], R0.map)),             % without what was carried before
    egomap_place(9, M0, [], V1, key_yellow, 0, Blind, _),
    Blind.motion == forward.

test(no_step_into_a_wall_where_the_view_cannot_tell) :-
    % facing a wall with walls either side (a one-cell corridor's end): a blocked step and
    % a step into the wall show the same view (what lies behind the wall stays hidden),
    % and a young model predicts the step succeeds; without the solid labels the
    % prediction places the agent inside the wall, with them the step is blocked
    rows_view([[unseen,unseen,unseen,unseen,unseen,unseen,unseen],
               [unseen,unseen,wall,wall,wall,unseen,unseen],
               [unseen,unseen,wall,agent,wall,unseen,unseen]], V0),
    egomap_place(9, [], [], V0, nothing, -1, R0, _),
    once(append(M0, [_], R0.map)),
    egomap_motion(9, forward, M0, Moved),
    append(Moved, [nothing], Pred),
    egomap_place(9, M0, Pred, V0, nothing, 0, Into, _),
    Into.motion == forward,
    egomap_place(9, M0, Pred, V0, nothing, 0, [wall], R1, _),
    R1.motion == stay,
    nth0(31, R1.map, wall).

:- end_tests(egomap).
