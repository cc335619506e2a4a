/*  beliefs.plt -- plunit tests for beliefs.pl, one group per belief rule.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/beliefs.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.  Positions are compared in centimetres.
*/

:- use_module(library(plunit)).
:- use_module(library(memfile)).

%   sightings(+Rays): a fresh episode whose first block had heading 0 at
%   the origin, then the target seen along each ray(N, X, Y, Dir).
sightings(Rays) :-
    beliefs:initialize,
    assertz(beliefs:initial_state(0.0, 0.0, 0.0)),
    forall(member(ray(N, X, Y, D), Rays),
           ( assertz(beliefs:sighting(N, X, Y, D)),
             retractall(beliefs:last_seen(_)),
             assertz(beliefs:last_seen(N)) )).

%   ray_to(+N, +X, +Y, +TX, +TY, -Ray): the exact sighting of (TX, TY) from (X, Y).
ray_to(N, X, Y, TX, TY, ray(N, X, Y, D)) :-
    D is atan2(TY - Y, TX - X) * 180 / pi.

cm(Metres, Cm) :- Cm is round(Metres * 100).

%   believed_at_2_02: three sightings that fix the target at (2, 0.2).
believed_at_2_02 :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 2.0, 0.2, R), [2-0.0-0.0, 3-0.3-(-0.2), 4-0.3-0.4],
            Rays),
    sightings(Rays).

%   turn_with(+Answer, +Block, -Op, -Sent, -Printed): decide/5 on turn N
%   against a server whose looking_Qbo answer is Answer ("" for none).
turn_with(Answer, N, Block, Op, Sent, Printed) :-
    open_string(Answer, In),
    new_memory_file(Mem),
    open_memory_file(Mem, write, Out),
    with_output_to(string(Printed), beliefs:decide(N, Block, In, Out, Op)),
    close(Out),
    memory_file_to_string(Mem, Sent),
    close(In).

:- begin_tests(triangulation).

test(three_rays_fix_the_target, Fix == 200-50-[2, 3, 4]) :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 2.0, 0.5, R), [2-0.0-0.0, 3-0.3-(-0.4), 4-0.6-0.4],
            Rays),
    sightings(Rays),
    beliefs:believed_target(0.6, 0.4, at(TX, TY, Turns)),
    cm(TX, CX), cm(TY, CY),
    Fix = CX-CY-Turns.

test(a_distractor_sighting_is_outvoted, Fix == 200-50-[2, 4, 5]) :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 2.0, 0.5, R), [2-0.0-0.0, 4-0.3-(-0.4), 5-0.6-0.4],
            [R2, R4, R5]),
    ray_to(3, 0.1, 0.0, 1.0, -1.5, Wrong),          % a red box far to the right
    sightings([R2, Wrong, R4, R5]),
    beliefs:believed_target(0.6, 0.4, at(TX, TY, Turns)),
    cm(TX, CX), cm(TY, CY),
    Fix = CX-CY-Turns.

test(two_crossing_rays_are_no_fix, Belief == along(Last)) :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 2.0, 0.5, R), [2-0.0-0.0, 3-0.3-(-0.4)], Rays),
    sightings(Rays),
    last(Rays, ray(_, _, _, Last)),
    beliefs:believed_target(0.3, -0.4, Belief).

test(parallel_rays_give_only_a_direction, Belief == along(0.0)) :-
    sightings([ray(2, 0.0, 0.0, 0.0), ray(3, 0.3, 0.0, 0.0)]),
    beliefs:believed_target(0.3, 0.0, Belief).

test(one_sighting_gives_only_a_direction, Belief == along(25.0)) :-
    sightings([ray(2, 0.0, 0.0, 25.0)]),
    beliefs:believed_target(0.0, 0.0, Belief).

test(never_seen_is_no_belief, fail) :-
    sightings([]),
    beliefs:believed_target(0.0, 0.0, _).

test(only_the_latest_sightings_count, Turns == [9, 10, 11, 12]) :-
    numlist(1, 12, Ns),
    maplist([N, R]>>( X is N * 0.1, ray_to(N, X, 0.0, 3.0, 1.0, R) ), Ns, Rays),
    sightings(Rays),
    beliefs:believed_target(1.2, 0.0, at(_, _, Turns)).

:- end_tests(triangulation).

:- begin_tests(choosing).

test(first_block_is_none_and_the_initial_state, Op-State == none-initial_state(12.5, 0.2, 0.6)) :-
    beliefs:initialize,
    turn_with("", 1, sensors(12.5, 0.2, 0.6, 0), Op, _, _),
    State = initial_state(_, _, _),
    beliefs:State.

test(in_sight_goes_toward_it, Op-Sent == forward_Qbo(-18.9268259345)-"looking_Qbo\n") :-
    sightings([]),
    turn_with("true\n-18.9268259345\n", 2, sensors(0.0, 0.0, 0.0, 0), Op, Sent, _).

test(in_sight_with_an_obstacle_goes_round, Op == search_Qbo(5.5)) :-
    sightings([]),
    turn_with("true\n5.5\n", 2, sensors(0.0, 0.0, 0.0, 1), Op, _, _).

test(never_seen_keeps_the_initial_direction, Op == forward_Qbo(0.0)) :-
    sightings([]),
    turn_with("false\n0.0\n", 2, sensors(30.0, 0.3, 0.0, 0), Op, _, _).

test(lost_goes_where_it_was_last_seen, Op == forward_Qbo(40.0)) :-
    sightings([ray(2, 0.0, 0.0, 40.0)]),
    turn_with("false\n0.0\n", 3, sensors(-20.0, 0.3, 0.0, 0), Op, _, _).

test(lost_goes_toward_the_triangulated_target, Heading == 45) :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 1.0, 1.0, R), [2-0.0-0.0, 3-0.3-0.0, 4-0.0-0.3],
            Rays),
    sightings(Rays),
    % now at (0.5, 0.5) heading 0: the target at (1, 1) is 45 degrees left
    turn_with("false\n0.0\n", 5, sensors(0.0, 0.5, 0.5, 0), forward_Qbo(H), _, _),
    Heading is round(H).

test(a_target_behind_is_turned_to_without_looking, Sent-Heading == ""-180) :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 0.0, 0.0, R), [2-1.0-0.5, 3-1.0-(-0.5), 4-1.5-0.0],
            Rays),
    sightings(Rays),
    % at (1, 0) heading 0: the target at the origin is straight behind
    turn_with("", 5, sensors(0.0, 1.0, 0.0, 0), forward_Qbo(H), Sent, _),
    Heading is round(H).

test(the_log_says_what_is_believed_and_why, true(sub_string(Printed, _, _, _, Why))) :-
    sightings([ray(2, 0.0, 0.0, 40.0)]),
    turn_with("false\n0.0\n", 3, sensors(-20.0, 0.3, 0.0, 0), _, _, Printed),
    Why = "belief: target along 40.0 (no fix yet), last seen 1 turns ago; heading 40.0: \c
           lost sight, in the direction it was last seen".

test(a_sighting_against_the_fix_is_suspect, Heading-Why == 8-"a distractor?") :-
    believed_at_2_02,
    % from (0.5, 0): the fix at (2, 0.2) is 7.6 deg left; "the target" is seen at -60
    turn_with("true\n-60.0\n", 5, sensors(0.0, 0.5, 0.0, 0), forward_Qbo(H), _, Printed),
    Heading is round(H),
    once(sub_string(Printed, _, _, _, "a distractor?")), Why = "a distractor?".

test(a_sighting_that_agrees_is_followed, Op == forward_Qbo(D)) :-
    believed_at_2_02,
    D is atan2(0.2, 1.5) * 180 / pi,
    format(string(Answer), "true~n~w~n", [D]),
    turn_with(Answer, 5, sensors(0.0, 0.5, 0.0, 0), Op, _, _).

:- end_tests(choosing).

:- begin_tests(contradiction).

%   looks from (0.5, 0) heading 0 that miss a target believed at (2, 0.2)
missed_looks(Looks, Left) :-
    believed_at_2_02,
    numlist(5, 7, Turns),
    length(Looks, Count),
    length(Used, Count),
    append(Used, _, Turns),
    forall(member(N, Used),
           turn_with("false\n0.0\n", N, sensors(0.0, 0.5, 0.0, 0), _, _, _)),
    findall(N, beliefs:sighting(N, _, _, _), Left).

test(two_missed_looks_keep_the_belief, Left == [2, 3, 4]) :-
    missed_looks([_, _], Left).

test(three_missed_looks_drop_it, Left == []) :-
    missed_looks([_, _, _], Left).

test(a_look_blocked_by_an_obstacle_is_no_contradiction, K == 0) :-
    believed_at_2_02,
    turn_with("false\n0.0\n", 5, sensors(0.0, 0.5, 0.0, 1), _, _, _),
    beliefs:contradicted(K).

test(a_sighting_clears_the_count, K == 0) :-
    missed_looks([_, _], _),
    turn_with("true\n5.0\n", 7, sensors(0.0, 0.5, 0.0, 0), _, _, _),
    beliefs:contradicted(K).

test(initialize_forgets_everything, Left-K == []-0) :-
    missed_looks([_, _], _),
    beliefs:initialize,
    findall(N, beliefs:sighting(N, _, _, _), Left),
    beliefs:contradicted(K).

:- end_tests(contradiction).

:- begin_tests(path_contradiction).

test(standing_on_the_believed_target_drops_it, Left == []) :-
    believed_at_2_02,
    turn_with("false\n0.0\n", 5, sensors(0.0, 1.9, 0.1, 0), _, _, _),
    findall(N, beliefs:sighting(N, _, _, _), Left).

test(standing_near_it_keeps_it, Left == [2, 3, 4]) :-
    believed_at_2_02,
    turn_with("false\n0.0\n", 5, sensors(0.0, 1.5, 0.2, 0), _, _, _),
    findall(N, beliefs:sighting(N, _, _, _), Left).

:- end_tests(path_contradiction).

:- begin_tests(missions).

%   on_goal(+Goal): a mission under way, its home at the origin, now playing Goal.
on_goal(Goal) :-
    beliefs:initialize,
    assertz(beliefs:home(0.0, 0.0)),
    beliefs:begin_goal(Goal),
    assertz(beliefs:initial_state(0.0, 0.0, 0.0)).

test(goals_must_be_a_list_of_atoms, error(type_error(list(atom), red))) :-
    beliefs:mission(localhost, 1, red).

test(the_mission_s_first_block_is_home, Home == home(0.5, 0.2)) :-
    beliefs:initialize,
    turn_with("", 1, sensors(0.0, 0.5, 0.2, 0), none, _, _),
    Home = home(_, _),
    beliefs:Home.

test(a_later_goal_keeps_home, Home-Initial == home(0.5, 0.2)-initial_state(90.0, 2.0, 1.0)) :-
    beliefs:initialize,
    beliefs:begin_goal(red),
    turn_with("", 1, sensors(0.0, 0.5, 0.2, 0), none, _, _),
    beliefs:file_sightings(red),
    beliefs:begin_goal(blue),
    turn_with("", 9, sensors(90.0, 2.0, 1.0, 0), none, _, _),
    Home = home(_, _), beliefs:Home,
    Initial = initial_state(_, _, _), beliefs:Initial.

test(a_target_s_sightings_wait_for_its_next_goal, Back-Meanwhile == [3, 4]-[]) :-
    on_goal(red),
    assertz(beliefs:sighting(3, 0.0, 0.0, 10.0)),
    assertz(beliefs:sighting(4, 0.3, 0.0, 12.0)),
    beliefs:file_sightings(red),
    beliefs:begin_goal(blue),
    findall(N, beliefs:sighting(N, _, _, _), Meanwhile),
    beliefs:file_sightings(blue),
    beliefs:begin_goal(red),
    findall(N, beliefs:sighting(N, _, _, _), Back).

test(a_reached_post_is_where_its_last_sighting_points, Cm == 65-0) :-
    on_goal(red),
    assertz(beliefs:sighting(3, 0.0, 0.0, 0.0)),
    beliefs:file_sightings(red),
    beliefs:post(red, PX, PY),
    cm(PX, CX), cm(PY, CY), Cm = CX-CY.

test(a_post_in_the_way_is_passed_beside, Heading == -47) :-
    on_goal(blue),
    assertz(beliefs:post(red, 0.5, 0.05)),   % just left of the way straight ahead
    with_output_to(string(_), beliefs:steer_clear(0.0, 0.0, 0.0, H)),
    Heading is round(H).

test(a_post_off_the_way_changes_nothing, Heading == 0.0) :-
    on_goal(blue),
    assertz(beliefs:post(red, 0.5, 1.0)),
    beliefs:steer_clear(0.0, 0.0, 0.0, Heading).

test(a_post_behind_is_left_behind, Heading == 180.0) :-
    on_goal(blue),
    assertz(beliefs:post(red, 0.2, 0.05)),   % near, but the way leads off from it
    beliefs:steer_clear(0.0, 0.0, 180.0, Heading).

test(the_goal_s_own_post_is_no_obstacle, Heading == 0.0) :-
    on_goal(red),
    assertz(beliefs:post(red, 0.5, 0.05)),
    beliefs:steer_clear(0.0, 0.0, 0.0, Heading).

test(home_is_headed_for_without_a_look, Sent-Heading == ""-180) :-
    on_goal(home),
    assertz(beliefs:track(1.0, 0.0, 1.0, 1.0, 0.0)),
    retract(beliefs:track(0.0, 0.0, 0.0, 0.0, 0.0)),
    turn_with("", 2, sensors(0.0, 1.0, 0.0, 0), forward_Qbo(H), Sent, _),
    Heading is round(H).

test(the_drift_is_fitted_to_the_rays, K == 2.0) :-
    % truly along x, 0.3 m a block, a post at (3, 1); the odometry turns 2 deg a metre
    on_goal(red),
    numlist(1, 10, Blocks),
    foldl([I, X0-Y0, X-Y]>>( S is I * 0.3,
                             X is X0 + 0.3 * cos(2 * S * pi / 180),
                             Y is Y0 + 0.3 * sin(2 * S * pi / 180),
                             assertz(beliefs:path_point(S, X, Y)),
                             D is atan2(1.0, 3.0 - S) * 180 / pi + 2 * S,
                             assertz(beliefs:ray_at(red, S, D)) ),
          Blocks, 0.0-0.0, _),
    beliefs:begin_goal(home),
    with_output_to(string(_), beliefs:estimate_drift),
    beliefs:drift_estimate(K, 10).

test(home_s_rings_widen_by_0_8_m, Radii == [50, 130, 210, 290]) :-
    findall(R, ( between(0, 60, I),
                 beliefs:ring_point(0.0, 0.0, I, X, Y),
                 R is round(100 * sqrt(X**2 + Y**2)) ), All),
    sort(All, Radii).

:- end_tests(missions).

:- begin_tests(looking_behind).

test(five_turns_out_of_sight_turn_round, Op-Printed == forward_Qbo(-150.0)-Log) :-
    sightings([ray(2, 0.0, 0.0, 40.0)]),
    turn_with("false\n0.0\n", 7, sensors(30.0, 1.0, 0.5, 0), Op, _, Printed),
    Log = "target not found\nbelief: target along 40.0 (no fix yet), last seen 5 turns ago; \c
           heading -150.0: out of sight too long: turn round, the next look covers what is \c
           behind\n".

test(then_back_to_the_last_seen_direction, Op == forward_Qbo(40.0)) :-
    sightings([ray(2, 0.0, 0.0, 40.0)]),
    turn_with("false\n0.0\n", 7, sensors(30.0, 1.0, 0.5, 0), _, _, _),
    turn_with("false\n0.0\n", 8, sensors(-150.0, 0.8, 0.4, 0), Op, _, _).

test(four_turns_are_not_yet_too_long, Op == forward_Qbo(40.0)) :-
    sightings([ray(2, 0.0, 0.0, 40.0)]),
    turn_with("false\n0.0\n", 6, sensors(30.0, 1.0, 0.5, 0), Op, _, _).

:- end_tests(looking_behind).
