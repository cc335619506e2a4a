/*  belief_state.plt -- plunit tests for belief_state.pl.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/belief_state.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.
*/

:- use_module(library(plunit)).

:- begin_tests(belief_state).

test(nothing_is_known_at_first, Known == 0-none-[]-[]) :-
    belief_state:initial_beliefs(S),
    Known = S.turn-S.home-S.sightings-S.notes.

test(notes_come_out_oldest_first_and_are_taken, Lines-Left == ["a~n"-[], "b ~w~n"-[1]]-[]) :-
    belief_state:initial_beliefs(S0),
    belief_state:note("a~n", [], S0, S1),
    belief_state:note("b ~w~n", [1], S1, S2),
    belief_state:notes(S2, S, Lines),
    Left = S.notes.

:- end_tests(belief_state).
