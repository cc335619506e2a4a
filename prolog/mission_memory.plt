/*  mission_memory.plt -- plunit tests for mission_memory.pl.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/beliefs.pl

    The memory as the goals of a mission use it is tested through
    beliefs.pl's turns (beliefs.plt, group missions); these are its parts.
*/

:- use_module(library(plunit)).

:- begin_tests(mission_memory).

test(the_other_goals_posts, Others == [post(blue, 1.0, 0.0)]) :-
    mission_memory:posts_but(red, [post(red, 0.5, 0.0), post(blue, 1.0, 0.0)], Others).

test(no_drift_before_it_is_fitted, K-Rays == 0.0-0) :-
    belief_state:initial_beliefs(S),
    mission_memory:drift(S, K, Rays).

test(no_path_no_drift, Drift == drift(0.0, 0)) :-
    belief_state:initial_beliefs(S0),
    mission_memory:estimate_drift(S0.put(path, []), S),
    Drift = S.drift.

:- end_tests(mission_memory).
