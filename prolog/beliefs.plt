/*  beliefs.plt -- plunit tests for beliefs.pl, one group per belief rule.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/beliefs.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.  Positions are compared in centimetres.
    A turn is decide/5 on a belief state made here: nothing is asserted, so
    no test needs a cleanup.
*/

:- use_module(library(plunit)).
:- use_module(library(yall)).

%   sightings(+Rays, -Beliefs): a goal whose first block had heading 0 at
%   the origin, then the target seen along each ray(N, X, Y, Dir).
sightings(Rays, S) :-
    belief_state:initial_beliefs(S0),
    (   last(Rays, ray(Last, _, _, _))
    ->  true
    ;   Last = none
    ),
    S = S0.put(_{initial: initial(0.0, 0.0, 0.0), goal_started: 1, sightings: Rays,
                 last_seen: Last}).

%   ray_to(+N, +X, +Y, +TX, +TY, -Ray): the exact sighting of (TX, TY) from (X, Y).
ray_to(N, X, Y, TX, TY, ray(N, X, Y, D)) :-
    D is atan2(TY - Y, TX - X) * 180 / pi.

cm(Metres, Cm) :- Cm is round(Metres * 100).

%   believed_at_2_02(-Beliefs): three sightings that fix the target at (2, 0.2).
believed_at_2_02(S) :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 2.0, 0.2, R), [2-0.0-0.0, 3-0.3-(-0.2), 4-0.3-0.4],
            Rays),
    sightings(Rays, S).

%   turn_with(+Answer, +N, +Block, +Beliefs0, -Beliefs, -Op, -Printed): turn N
%   with Block, the look answered Answer (looked(Found, Dir), or not_asked
%   when the turn must not look); Printed is what the loop would print.
turn_with(Answer, N, Block, S0, S, Op, Printed) :-
    Before is N - 1,
    beliefs:decide(Block, Answer, S0.put(turn, Before), S1, Op),
    belief_state:notes(S1, S, Lines),
    with_output_to(string(Printed), forall(member(F-A, Lines), format(F, A))).

turn_with(Answer, N, Block, S0, Op) :-
    turn_with(Answer, N, Block, S0, _, Op, _).

sightings_left(S, Left) :-
    findall(N, member(ray(N, _, _, _), S.sightings), Left).

:- begin_tests(choosing).

test(first_block_is_none_and_the_initial_state, Op-State == none-initial(12.5, 0.2, 0.6)) :-
    belief_state:initial_beliefs(S0),
    turn_with(not_asked, 1, sensors(12.5, 0.2, 0.6, 0), S0, S, Op, _),
    State = S.initial.

test(in_sight_goes_toward_it, Op == forward_Qbo(-18.9268259345)) :-
    sightings([], S),
    turn_with(looked(true, -18.9268259345), 2, sensors(0.0, 0.0, 0.0, 0), S, Op).

test(in_sight_with_an_obstacle_goes_round, Op == search_Qbo(5.5)) :-
    sightings([], S),
    turn_with(looked(true, 5.5), 2, sensors(0.0, 0.0, 0.0, 1), S, Op).

test(never_seen_keeps_the_initial_direction, Op == forward_Qbo(0.0)) :-
    sightings([], S),
    turn_with(looked(false, 0.0), 2, sensors(30.0, 0.3, 0.0, 0), S, Op).

test(lost_goes_where_it_was_last_seen, Op == forward_Qbo(40.0)) :-
    sightings([ray(2, 0.0, 0.0, 40.0)], S),
    turn_with(looked(false, 0.0), 3, sensors(-20.0, 0.3, 0.0, 0), S, Op).

test(lost_goes_toward_the_triangulated_target, Heading == 45) :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 1.0, 1.0, R), [2-0.0-0.0, 3-0.3-0.0, 4-0.0-0.3],
            Rays),
    sightings(Rays, S),
    % now at (0.5, 0.5) heading 0: the target at (1, 1) is 45 degrees left
    turn_with(looked(false, 0.0), 5, sensors(0.0, 0.5, 0.5, 0), S, forward_Qbo(H)),
    Heading is round(H).

test(a_target_behind_is_turned_to_without_looking, Heading == 180) :-
    maplist([N-X-Y, R]>>ray_to(N, X, Y, 0.0, 0.0, R), [2-1.0-0.5, 3-1.0-(-0.5), 4-1.5-0.0],
            Rays),
    sightings(Rays, S),
    % at (1, 0) heading 0: the target at the origin is straight behind
    turn_with(not_asked, 5, sensors(0.0, 1.0, 0.0, 0), S, forward_Qbo(H)),
    Heading is round(H).

test(a_turn_that_must_look_is_not_answered_without_one, error(domain_error(look_answer, _))) :-
    sightings([], S),
    turn_with(not_asked, 2, sensors(0.0, 0.0, 0.0, 0), S, _).

test(the_log_says_what_is_believed_and_why, Printed == Log) :-
    sightings([ray(2, 0.0, 0.0, 40.0)], S),
    turn_with(looked(false, 0.0), 3, sensors(-20.0, 0.3, 0.0, 0), S, _, _, Printed),
    Log = "target not found\nbelief: target along 40.0 (no fix yet), last seen 1 turns ago; \c
           heading 40.0: lost sight, in the direction it was last seen\n".

test(a_sighting_against_the_fix_is_suspect, Heading-Why == 8-true) :-
    believed_at_2_02(S),
    % from (0.5, 0): the fix at (2, 0.2) is 7.6 deg left; "the target" is seen at -60
    turn_with(looked(true, -60.0), 5, sensors(0.0, 0.5, 0.0, 0), S, _, forward_Qbo(H),
              Printed),
    Heading is round(H),
    (   sub_string(Printed, _, _, _, "a distractor?")
    ->  Why = true
    ;   Why = false
    ).

test(a_sighting_that_agrees_is_followed, Op == forward_Qbo(D)) :-
    believed_at_2_02(S),
    D is atan2(0.2, 1.5) * 180 / pi,
    turn_with(looked(true, D), 5, sensors(0.0, 0.5, 0.0, 0), S, Op).

:- end_tests(choosing).

:- begin_tests(contradiction).

%   missed_looks(+Count, -Beliefs): Count looks from (0.5, 0) heading 0,
%   turns 5 on, that miss a target believed at (2, 0.2).
missed_looks(Count, S) :-
    believed_at_2_02(S0),
    Last is 4 + Count,
    numlist(5, Last, Turns),
    foldl([N, Si, So]>>turn_with(looked(false, 0.0), N, sensors(0.0, 0.5, 0.0, 0), Si, So,
                                 _, _),
          Turns, S0, S).

test(two_missed_looks_keep_the_belief, Left == [2, 3, 4]) :-
    missed_looks(2, S),
    sightings_left(S, Left).

test(three_missed_looks_drop_it, Left == []) :-
    missed_looks(3, S),
    sightings_left(S, Left).

test(a_look_blocked_by_an_obstacle_is_no_contradiction, K == 0) :-
    believed_at_2_02(S0),
    turn_with(looked(false, 0.0), 5, sensors(0.0, 0.5, 0.0, 1), S0, S, _, _),
    K = S.contradicted.

test(a_sighting_clears_the_count, K == 0) :-
    missed_looks(2, S0),
    turn_with(looked(true, 5.0), 7, sensors(0.0, 0.5, 0.0, 0), S0, S, _, _),
    K = S.contradicted.

:- end_tests(contradiction).

:- begin_tests(path_contradiction).

test(standing_on_the_believed_target_drops_it, Left == []) :-
    believed_at_2_02(S0),
    turn_with(looked(false, 0.0), 5, sensors(0.0, 1.9, 0.1, 0), S0, S, _, _),
    sightings_left(S, Left).

test(standing_near_it_keeps_it, Left == [2, 3, 4]) :-
    believed_at_2_02(S0),
    turn_with(looked(false, 0.0), 5, sensors(0.0, 1.5, 0.2, 0), S0, S, _, _),
    sightings_left(S, Left).

:- end_tests(path_contradiction).

:- begin_tests(missions).

%   on_goal(+Goal, -Beliefs): a mission under way, its home at the origin,
%   now playing Goal, its first block seen at the origin heading 0.
on_goal(Goal, S) :-
    belief_state:initial_beliefs(S0),
    mission_memory:begin_goal(Goal, S0.put(home, home(0.0, 0.0)), S1),
    S = S1.put(initial, initial(0.0, 0.0, 0.0)).

test(goals_must_be_a_list_of_atoms, error(type_error(list(atom), red))) :-
    beliefs:mission(localhost, 1, red).

test(the_mission_s_first_block_is_home, Home == home(0.5, 0.2)) :-
    belief_state:initial_beliefs(S0),
    turn_with(not_asked, 1, sensors(0.0, 0.5, 0.2, 0), S0, S, none, _),
    Home = S.home.

test(a_later_goal_keeps_home, Home-Initial == home(0.5, 0.2)-initial(90.0, 2.0, 1.0)) :-
    belief_state:initial_beliefs(S0),
    mission_memory:begin_goal(red, S0, S1),
    turn_with(not_asked, 1, sensors(0.0, 0.5, 0.2, 0), S1, S2, none, _),
    mission_memory:file_sightings(red, S2, S3),
    mission_memory:begin_goal(blue, S3, S4),
    turn_with(not_asked, 9, sensors(90.0, 2.0, 1.0, 0), S4, S, none, _),
    Home = S.home,
    Initial = S.initial.

test(a_target_s_sightings_wait_for_its_next_goal, Back-Meanwhile == [3, 4]-[]) :-
    on_goal(red, S0),
    mission_memory:file_sightings(red, S0.put(sightings, [ray(3, 0.0, 0.0, 10.0),
                                                   ray(4, 0.3, 0.0, 12.0)]), S1),
    mission_memory:begin_goal(blue, S1, S2),
    sightings_left(S2, Meanwhile),
    mission_memory:file_sightings(blue, S2, S3),
    mission_memory:begin_goal(red, S3, S4),
    sightings_left(S4, Back).

test(a_reached_post_is_where_its_last_sighting_points, Cm == 65-0) :-
    on_goal(red, S0),
    mission_memory:file_sightings(red, S0.put(sightings, [ray(3, 0.0, 0.0, 0.0)]), S),
    memberchk(post(red, PX, PY), S.posts),
    cm(PX, CX), cm(PY, CY), Cm = CX-CY.

test(a_post_in_the_way_is_passed_beside, Heading-Said == -47-true) :-
    on_goal(blue, S0),
    S1 = S0.put(posts, [post(red, 0.5, 0.05)]),   % just left of the way straight ahead
    beliefs:steer_clear_of_posts(0.0, 0.0, 0.0, H, S1, S),
    Heading is round(H),
    (   S.notes = [_|_]
    ->  Said = true
    ;   Said = false
    ).

test(the_goal_s_own_post_is_no_obstacle, Heading == 0.0) :-
    on_goal(red, S0),
    beliefs:steer_clear_of_posts(0.0, 0.0, 0.0, Heading,
                                 S0.put(posts, [post(red, 0.5, 0.05)]), _).

test(home_is_headed_for_without_a_look, Heading == 180) :-
    on_goal(home, S0),
    S1 = S0.put(_{track: track(1.0, 0.0, 1.0, 1.0, 0.0), path: [1.0-1.0-0.0]}),
    turn_with(not_asked, 2, sensors(0.0, 1.0, 0.0, 0), S1, forward_Qbo(H)),
    Heading is round(H).

test(the_drift_is_fitted_to_the_rays, K == 2.0) :-
    % truly along x, 0.3 m a block, a post at (3, 1); the odometry turns 2 deg a metre
    on_goal(red, S0),
    numlist(1, 10, Blocks),
    foldl([I, X0-Y0-P0-R0, X-Y-[S-X-Y|P0]-[ray_at(red, S, D)|R0]]>>(
              S is I * 0.3,
              X is X0 + 0.3 * cos(2 * S * pi / 180),
              Y is Y0 + 0.3 * sin(2 * S * pi / 180),
              D is atan2(1.0, 3.0 - S) * 180 / pi + 2 * S ),
          Blocks, 0.0-0.0-[]-[], _-_-Path-Rays),
    mission_memory:begin_goal(home, S0.put(_{path: Path, rays: Rays}), S1),
    mission_memory:estimate_drift(S1, S),
    drift(K, 10) = S.drift.

:- end_tests(missions).

:- begin_tests(looking_behind).

test(five_turns_out_of_sight_turn_round, Op-Printed == forward_Qbo(-150.0)-Log) :-
    sightings([ray(2, 0.0, 0.0, 40.0)], S),
    turn_with(looked(false, 0.0), 7, sensors(30.0, 1.0, 0.5, 0), S, _, Op, Printed),
    Log = "target not found\nbelief: target along 40.0 (no fix yet), last seen 5 turns ago; \c
           heading -150.0: out of sight too long: turn round, the next look covers what is \c
           behind\n".

test(then_back_to_the_last_seen_direction, Op == forward_Qbo(40.0)) :-
    sightings([ray(2, 0.0, 0.0, 40.0)], S0),
    turn_with(looked(false, 0.0), 7, sensors(30.0, 1.0, 0.5, 0), S0, S1, _, _),
    turn_with(looked(false, 0.0), 8, sensors(-150.0, 0.8, 0.4, 0), S1, Op).

test(four_turns_are_not_yet_too_long, Op == forward_Qbo(40.0)) :-
    sightings([ray(2, 0.0, 0.0, 40.0)], S),
    turn_with(looked(false, 0.0), 6, sensors(30.0, 1.0, 0.5, 0), S, Op).

:- end_tests(looking_behind).

:- begin_tests(obstacles_met).

%   wall_met(-Beliefs): last seen straight ahead on turn 2, when the
%   sonars found a wall 0.42 m ahead of the origin.
wall_met(S) :-
    sightings([ray(2, 0.0, 0.0, 0.0)], S0),
    obstacles:echo_points(0.0, 0.0, 0.0, Wall),
    S = S0.put(echoes, [2-Wall]).

test(a_block_with_an_obstacle_is_remembered, Turns == [3]) :-
    sightings([], S0),
    turn_with(looked(false, 0.0), 3, sensors(0.0, 0.0, 0.0, 1), S0, S, _, _),
    pairs_keys(S.echoes, Turns).

test(a_way_into_an_obstacle_met_before_is_searched_round_it, Round == true) :-
    wall_met(S),
    turn_with(looked(false, 0.0), 3, sensors(0.0, -0.1, 0.0, 0), S, _, search_Qbo(H),
              Printed),
    (   abs(H) > 20,
        sub_string(Printed, _, _, _, "obstacles met before are in the way (3 points)")
    ->  Round = true
    ;   Round = H-Printed
    ).

test(the_obstacle_in_front_now_is_left_to_search_Qbo, Op == search_Qbo(0.0)) :-
    % the same wall found only now: the server's scan sees it whole
    sightings([ray(2, 0.0, 0.0, 0.0)], S),
    turn_with(looked(false, 0.0), 3, sensors(0.0, 0.0, 0.0, 1), S, Op).

test(a_look_behind_goes_back_past_what_it_met, Op == forward_Qbo(180.0)) :-
    wall_met(S0),
    S = S0.put(_{last_seen: 1}),
    turn_with(looked(false, 0.0), 7, sensors(0.0, -0.1, 0.0, 0), S, Op).

test(a_new_goal_forgets_the_obstacles, Echoes == []) :-
    wall_met(S0),
    mission_memory:begin_goal(blue, S0, S),
    Echoes = S.echoes.

:- end_tests(obstacles_met).
