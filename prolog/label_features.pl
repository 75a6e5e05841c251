:- module(label_features,
          [ label_feature/3,            % ?Label, ?Feature, ?Value
            label_feature_names/1       % -Names
          ]).
:- use_module(library(lists)).

/** <module> A label read as features: type, colour, state

Labels are atoms. A label names its object's *type*, then maybe its *colour*, then maybe
its *state*, joined by `_`, as MiniGrid's adapter writes them (lead1/envs/minigrid_view.py):

    door_red_closed     type door, colour red, state closed
    key_blue            type key, colour blue
    wall                type wall

This is the one place that reading is defined: the goal test (goal.pl, its mission
features) relates a mission's words (`mission_colour`, `mission_type`) to the features of
a cell's or an attribute's label through label_feature/3. Any label reads so (the paper's
`ground` is type ground, with no colour or state); a label of more than three parts reads
its first three. `unknown` (a cell the world model cannot predict) is type unknown, so it
matches no mission's object.

    ?- label_feature(door_red_closed, F, V).
    F = type, V = door ;
    F = colour, V = red ;
    F = state, V = closed.
*/

:- dynamic label_features_/2.          % Label, [Feature-Value, ...] (a cache)

%!  label_feature_names(-Names:list) is det.
%
%   The features a label can have, in the order its parts give them.
label_feature_names([type, colour, state]).

%!  label_feature(+Label, ?Feature, ?Value) is nondet.
%
%   Label's Feature has Value (see the module header).
label_feature(Label, Feature, Value) :-
    atom(Label),
    (   label_features_(Label, Fs)
    ->  true
    ;   atomic_list_concat(Parts, '_', Label),
        label_feature_names(Names),
        findall(F-P, ( nth1(I, Names, F), nth1(I, Parts, P), P \== '' ), Fs),
        assertz(label_features_(Label, Fs))
    ),
    member(Feature-Value, Fs).
