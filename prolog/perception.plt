/*  perception.plt -- plunit tests for perception.pl: perceiving, believing.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/perception.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.  Positions are compared in centimetres.
*/

:- use_module(library(plunit)).
:- use_module(library(yall)).

:- begin_tests(perception).

%   seen(+Rays, -Beliefs): beliefs whose sightings are Rays, the latest last.
seen(Rays, S) :-
    belief_state:initial_beliefs(S0),
    (   last(Rays, ray(Last, _, _, _))
    ->  true
    ;   Last = none
    ),
    S = S0.put(_{sightings: Rays, last_seen: Last, turn: 5}).

rays_to(TX, TY, Origins, Rays) :-
    maplist({TX, TY}/[N-X-Y, ray(N, X, Y, D)]>>(D is atan2(TY - Y, TX - X) * 180 / pi),
            Origins, Rays).

cm(Metres, Cm) :- Cm is round(Metres * 100).


test(three_agreeing_sightings_fix_the_target, Fix == 200-50-[2, 3, 4]) :-
    rays_to(2.0, 0.5, [2-0.0-0.0, 3-0.3-(-0.4), 4-0.6-0.4], Rays),
    seen(Rays, S),
    perception:believed_target(S, at(TX, TY, Turns)),
    cm(TX, CX), cm(TY, CY), Fix = CX-CY-Turns.

test(two_sightings_give_only_the_latest_direction, Belief == along(Last)) :-
    rays_to(2.0, 0.5, [2-0.0-0.0, 3-0.3-(-0.4)], Rays),
    seen(Rays, S),
    last(Rays, ray(_, _, _, Last)),
    perception:believed_target(S, Belief).

test(never_seen_is_no_belief, fail) :-
    seen([], S),
    perception:believed_target(S, _).

test(only_the_latest_sightings_count, Turns == [9, 10, 11, 12]) :-
    numlist(1, 12, Ns),
    findall(N-X-0.0, ( member(N, Ns), X is N * 0.1 ), Origins),
    rays_to(3.0, 1.0, Origins, Rays),
    seen(Rays, S),
    perception:believed_target(S, at(_, _, Turns)).

test(the_fix_before_a_turn_ignores_its_sighting, Cm == 200-50) :-
    rays_to(2.0, 0.5, [2-0.0-0.0, 3-0.3-(-0.4), 4-0.6-0.4], Rays),
    append(Rays, [ray(5, 0.6, 0.4, -80.0)], All),     % turn 5 saw a distractor
    seen(All, S),
    perception:prior_fix(S, 5, PX, PY),
    cm(PX, CX), cm(PY, CY), Cm = CX-CY.

test(a_sighting_is_kept_as_a_ray_of_the_goal,
     Kept == [ray(5, 0.5, 0.2, 30.0)]-[ray_at(red, 0.0, 30.0)]-5) :-
    seen([], S0),
    perception:perceive(true, 30.0, 0.0, 0.5, 0.2, 0, S0.put(goal, red), S),
    Kept = S.sightings-S.rays-S.last_seen.

test(a_missed_look_where_the_target_should_be_counts, K == 1) :-
    rays_to(2.0, 0.2, [2-0.0-0.0, 3-0.3-(-0.2), 4-0.3-0.4], Rays),
    seen(Rays, S0),
    perception:perceive(false, 0.0, 0.0, 0.5, 0.0, 0, S0, S),
    K = S.contradicted.

test(a_missed_look_away_from_the_target_does_not, K == 0) :-
    rays_to(2.0, 0.2, [2-0.0-0.0, 3-0.3-(-0.2), 4-0.3-0.4], Rays),
    seen(Rays, S0),
    perception:perceive(false, 0.0, 180.0, 0.5, 0.0, 0, S0, S),
    K = S.contradicted.

test(standing_on_the_belief_drops_it_and_says_so, Left-Said == []-1) :-
    rays_to(2.0, 0.2, [2-0.0-0.0, 3-0.3-(-0.2), 4-0.3-0.4], Rays),
    seen(Rays, S0),
    perception:drop_a_belief_the_path_contradicts(1.9, 0.1, S0, S),
    Left = S.sightings,
    length(S.notes, Said).

:- end_tests(perception).
