/*  ways.plt -- plunit tests for ways.pl: round posts, round home.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/ways.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.  Positions are compared in centimetres.
*/

:- use_module(library(plunit)).

:- begin_tests(posts).

test(a_post_in_the_way_is_passed_beside, Heading-Passing == -47-post(red, 0.5, 0.05)) :-
    % just left of the way straight ahead: pass it on the right
    ways:steer_clear(0.0, 0.0, [post(red, 0.5, 0.05)], 0.0, H, Passing),
    Heading is round(H).

test(a_post_off_the_way_changes_nothing, Heading-Passing == 0.0-none) :-
    ways:steer_clear(0.0, 0.0, [post(red, 0.5, 1.0)], 0.0, Heading, Passing).

test(a_post_behind_is_left_behind, Heading-Passing == 180.0-none) :-
    ways:steer_clear(0.0, 0.0, [post(red, 0.2, 0.05)], 180.0, Heading, Passing).

test(the_nearest_post_in_the_way_is_passed, Name == blue) :-
    ways:steer_clear(0.0, 0.0, [post(red, 0.8, 0.0), post(blue, 0.5, -0.05)], 0.0, _,
                     post(Name, _, _)).

test(a_post_as_near_as_the_clearance_is_turned_from_square, Heading == 88) :-
    % 0.3 m away, 1.9 degrees right: square to it is -91.9 or 88.1, the nearer to 0
    ways:steer_clear(0.0, 0.0, [post(red, 0.3, -0.01)], 0.0, H, _),
    Heading is round(H).

:- end_tests(posts).

:- begin_tests(home).

test(far_from_home_it_heads_home, Aim == 0.0-0.0-none) :-
    ways:home_aim(0.0, 0.0, 2.0, 1.0, none, AX, AY, Waypoint),
    Aim = AX-AY-Waypoint.

test(arrived_the_search_begins_on_the_first_ring, Waypoint-R == 0-50) :-
    ways:home_aim(0.0, 0.0, 0.1, 0.1, none, AX, AY, Waypoint),
    R is round(100 * sqrt(AX**2 + AY**2)).

test(a_waypoint_reached_gives_the_next, Waypoint == 4) :-
    ways:ring_point(0.0, 0.0, 3, PX, PY),
    ways:home_aim(0.0, 0.0, PX, PY, 3, _, _, Waypoint).

test(the_search_goes_on_once_begun, Waypoint == 3) :-
    ways:home_aim(0.0, 0.0, 2.0, 1.0, 3, _, _, Waypoint).

test(home_s_rings_widen_by_0_8_m, Radii == [50, 130, 210, 290]) :-
    findall(R, ( between(0, 60, I),
                 ways:ring_point(0.0, 0.0, I, X, Y),
                 R is round(100 * sqrt(X**2 + Y**2)) ), All),
    sort(All, Radii).

test(after_the_fourth_ring_the_first_again, P == Q) :-
    % 4 + 11 + 17 + 23 points on the rings of 0.5, 1.3, 2.1 and 2.9 m
    ways:ring_point(0.0, 0.0, 55, PX, PY), P = PX-PY,
    ways:ring_point(0.0, 0.0, 0, QX, QY), Q = QX-QY.

test(a_waypoint_is_an_integer, error(type_error(integer, two))) :-
    ways:ring_point(0.0, 0.0, two, _, _).

:- end_tests(home).
