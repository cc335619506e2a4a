/*  obstacles.plt -- plunit tests for obstacles.pl: echoes remembered, ways round them.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/obstacles.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.  Positions are compared in centimetres,
    headings in whole degrees.
*/

:- use_module(library(plunit)).
:- use_module(library(yall)).

point_cm(point(X, Y), XC-YC) :- XC is round(X * 100), YC is round(Y * 100).

%   holds(:Goal, -Bool): whether Goal succeeds, for test(Name, Bool == true).
holds(Goal, Bool) :- ( call(Goal) -> Bool = true ; Bool = false ).

%   trap(-Points): a U opening north, as graded level 5's: its back wall
%   along y = -2 from x = -0.6 to 0.6, its arms up to y = -1.25.
trap(Points) :-
    findall(point(X, -2.0), ( between(-4, 4, K), X is K * 0.15 ), Back),
    findall(point(X, Y), ( member(X, [-0.6, 0.6]), between(1, 5, K), Y is -2.0 + K * 0.15 ),
            Arms),
    append(Back, Arms, Points).

:- begin_tests(echoes).

test(an_echo_is_a_wall_across_the_front, Cms == [15-(-202), 0-(-202), -15-(-202)]) :-
    % facing south at (0, -1.6): left is east
    obstacles:echo_points(-90.0, 0.0, -1.6, Points),
    maplist(point_cm, Points, Cms).

test(a_heading_that_is_not_a_number_is_refused, error(type_error(number, east), _)) :-
    obstacles:echo_points(east, 0.0, 0.0, _).

:- end_tests(echoes).

:- begin_tests(ways_round).

test(no_points_keep_the_heading, Heading-How == 30.0-clear) :-
    obstacles:way_round(0.0, 0.0, 30.0, none, [], Heading, How).

test(points_beside_the_way_keep_it, How == clear) :-
    obstacles:way_round(0.0, 0.0, 0.0, none, [point(0.5, 0.5), point(0.5, -0.5)], _, How).

test(points_behind_keep_the_way, How == clear) :-
    obstacles:way_round(0.0, 0.0, 0.0, none, [point(-0.35, 0.0)], _, How).

test(points_beyond_the_lookahead_keep_the_way, How == clear) :-
    obstacles:way_round(0.0, 0.0, 0.0, none, [point(1.5, 0.0)], _, How).

test(a_wall_ahead_is_passed_at_its_nearer_end, Side == left) :-
    % a wall across the way from y = -1 to 0.3: round its nearer end, the left one
    findall(point(0.6, Y), ( between(-10, 3, K), Y is K * 0.1 ), Wall),
    obstacles:way_round(0.0, 0.0, 0.0, point(2.0, 0.0), Wall, Heading, planned),
    (   Heading > 0
    ->  Side = left
    ;   Side = right
    ).

test(in_the_trap_the_way_out_is_its_mouth, Out == true) :-
    % at its bottom, the target beyond the back wall: the way leads north first
    trap(Points),
    obstacles:way_round(0.0, -1.7, -95.0, point(-0.4, -4.8), Points, Heading, planned),
    holds(( Heading > 20, Heading < 160 ), Out).

test(above_the_trap_the_way_goes_round_an_arm, Round == true) :-
    trap(Points),
    obstacles:way_round(0.0, -0.8, -95.0, point(-0.4, -4.8), Points, Heading, planned),
    holds(( abs(Heading) > 120 ; abs(Heading) < 60 ), Round).

test(the_leg_keeps_clear_of_every_point, Clear == true) :-
    trap(Points),
    obstacles:way_round(0.0, -0.8, -95.0, point(-0.4, -4.8), Points, Heading, planned),
    AX is 0.9 * cos(Heading * pi / 180), AY is -0.8 + 0.9 * sin(Heading * pi / 180),
    holds(obstacles:clear_leg(0.0, -0.8, AX, AY, Points), Clear).

test(without_a_goal_the_plan_leads_along_the_wanted_heading, Toward == true) :-
    % a short wall straight ahead, nothing else: round it, still eastward
    obstacles:way_round(0.0, 0.0, 0.0, none,
                        [point(0.5, 0.15), point(0.5, 0.0), point(0.5, -0.15)], Heading, planned),
    holds(abs(Heading) < 80, Toward).

:- end_tests(ways_round).

:- begin_tests(running_into).

test(a_point_ahead_within_clearance, true) :-
    obstacles:runs_into(0.0, 0.0, 0.0, [point(0.8, 0.2)]).

test(a_point_past_the_clearance_beside, fail) :-
    obstacles:runs_into(0.0, 0.0, 0.0, [point(0.8, 0.35)]).

:- end_tests(running_into).
