:- use_module('../experience').

:- begin_tests(experience).

test(identical_triples_stored_once, [cleanup(clear_experience(t_exp))]) :-
    clear_experience(t_exp),
    add_transition(t_exp, [a, b], up, [b, b], New1),
    add_transition(t_exp, [a, b], up, [b, b], New2),
    add_transition(t_exp, [a, b], down, [a, a], New3),
    New1 == true, New2 == false, New3 == true,
    transition_count(t_exp, 2).

test(contradiction_raises, [ cleanup(clear_experience(t_exp)),
                             throws(error(lead1_contradiction([a, b], up, [b, b], [a, b]), _)) ]) :-
    clear_experience(t_exp),
    add_transition(t_exp, [a, b], up, [b, b], _),
    add_transition(t_exp, [a, b], up, [a, b], _).

test(contradiction_has_a_message, [cleanup(clear_experience(t_exp))]) :-
    clear_experience(t_exp),
    add_transition(t_exp, [a, b], up, [b, b], _),
    catch(add_transition(t_exp, [a, b], up, [a, b], _), E, true),
    phrase('$messages':translate_message(E), Lines),
    with_output_to(string(S), print_message_lines(current_output, '', Lines)),
    sub_string(S, _, _, _, "contradictory").

test(stores_are_per_model, [cleanup((clear_experience(t_exp), clear_experience(t_exp2)))]) :-
    clear_experience(t_exp), clear_experience(t_exp2),
    add_transition(t_exp, [a], up, [b], _),
    add_transition(t_exp2, [a], up, [a], _),          % no contradiction across models
    transition_count(t_exp, 1),
    transition_count(t_exp2, 1).

test(clear_bumps_generation) :-
    clear_experience(t_exp),
    experience_state(t_exp, G1, 0),
    add_transition(t_exp, [a], up, [b], _),
    experience_state(t_exp, G1, 1),
    clear_experience(t_exp),
    experience_state(t_exp, G2, 0),
    G2 > G1.

test(wrong_length_rejected, [ cleanup(clear_experience(t_exp)),
                              throws(error(domain_error(percept_of_length(2), [a, b, c]), _)) ]) :-
    clear_experience(t_exp),
    add_transition(t_exp, [a, b], up, [b, b], _),
    add_transition(t_exp, [a, b, c], up, [b, b, c], _).

test(next_length_must_match, [throws(error(domain_error(next_percept_of_length(2), [b]), _))]) :-
    add_transition(t_exp_len, [a, b], up, [b], _).

test(non_atoms_rejected, [throws(error(type_error(atom, 1), _))]) :-
    add_transition(t_exp_type, [1, b], up, [b, b], _).

% the percept check reads each distinct element once (atom_list/1): what must_be/2
% refused is still refused, with must_be/2's error
test(non_atom_among_repeated_labels_rejected, [throws(error(type_error(atom, 3), _))]) :-
    add_transition(t_exp, [a, a, 3, a], up, [a, a, a, a], _).
test(partial_percept_rejected, [throws(error(instantiation_error, _))]) :-
    add_transition(t_exp, [a, _, a], up, [a, a, a], _).
test(next_not_a_list_rejected, [throws(error(type_error(list(atom), foo), _))]) :-
    add_transition(t_exp, [a], up, foo, _).

% each distinct percept crosses the bridge once: triples of positions into a percept list
test(shared_add_and_slice_round_trip, [cleanup(clear_experience(t_exp))]) :-
    clear_experience(t_exp),
    add_shared_transitions(t_exp, [[a, b], [b, b], [b, a]],
                           [[0, up, 1], [0, up, 1], [1, left, 2], [2, up, 0]], Added),
    Added == 3,
    experience_triples(t_exp, Triples),
    Triples == [[[a, b], up, [b, b]], [[b, b], left, [b, a]], [[b, a], up, [a, b]]],
    experience_shared_slice(t_exp, 1, 3, Ps, Ts),
    Ps == [[a, b], [b, b], [b, a]],
    Ts == [[0, up, 1], [1, left, 2], [2, up, 0]],
    experience_shared_slice(t_exp, 2, 3, Ps2, Ts2),   % positions are the slice's own
    Ps2 == [[b, b], [b, a], [a, b]],
    Ts2 == [[0, left, 1], [1, up, 2]].
test(shared_triple_out_of_range_rejected,
     [ cleanup(clear_experience(t_exp)),
       throws(error(type_error(shared_transition_triple, [0, up, 2]), _)) ]) :-
    add_shared_transitions(t_exp, [[a], [b]], [[0, up, 2]], _).

test(bulk_add_and_triples, [cleanup(clear_experience(t_exp))]) :-
    clear_experience(t_exp),
    add_transitions(t_exp, [[[a, b], up, [b, b]], [[a, b], up, [b, b]], [[b, b], left, [b, a]]],
                    Added),
    Added == 2,
    experience_triples(t_exp, Ts),
    Ts == [[[a, b], up, [b, b]], [[b, b], left, [b, a]]],
    experience_width(t_exp, 2).

test(instances_are_compounds, [cleanup(clear_experience(t_exp))]) :-
    clear_experience(t_exp),
    add_transition(t_exp, [a, b], up, [b, c], _),
    experience_instance(t_exp, 1, P, up, N),
    arg(2, P, b), arg(2, N, c).

:- end_tests(experience).
