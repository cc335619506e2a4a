/*  rays.plt -- plunit tests for rays.pl: where sightings meet.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/rays.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.  Positions are compared in centimetres.
*/

:- use_module(library(plunit)).
:- use_module(library(yall)).

:- begin_tests(triangulation).

%   ray_to(+N, +X, +Y, +TX, +TY, -Ray): the exact sighting of (TX, TY) from (X, Y).
ray_to(N, X, Y, TX, TY, ray(N, X, Y, D)) :-
    D is atan2(TY - Y, TX - X) * 180 / pi.

rays_to(TX, TY, Origins, Rays) :-
    maplist({TX, TY}/[N-X-Y, R]>>ray_to(N, X, Y, TX, TY, R), Origins, Rays).

cm(Metres, Cm) :- Cm is round(Metres * 100).


test(three_rays_fix_the_target, Fix == 200-50-[2, 3, 4]) :-
    rays_to(2.0, 0.5, [2-0.0-0.0, 3-0.3-(-0.4), 4-0.6-0.4], Rays),
    rays:triangulate(Rays, TX, TY, Turns),
    cm(TX, CX), cm(TY, CY),
    Fix = CX-CY-Turns.

test(a_distractor_ray_is_outvoted, Turns == [2, 4, 5]) :-
    rays_to(2.0, 0.5, [2-0.0-0.0, 4-0.3-(-0.4), 5-0.6-0.4], [R2, R4, R5]),
    ray_to(3, 0.1, 0.0, 1.0, -1.5, Wrong),          % a red box far to the right
    rays:triangulate([R2, Wrong, R4, R5], _, _, Turns).

test(two_rays_always_cross_and_are_no_fix, fail) :-
    rays_to(2.0, 0.5, [2-0.0-0.0, 3-0.3-(-0.4)], Rays),
    rays:triangulate(Rays, _, _, _).

test(parallel_rays_never_cross, fail) :-
    rays:triangulate([ray(2, 0.0, 0.0, 0.0), ray(3, 0.3, 0.0, 0.0),
                      ray(4, 0.6, 0.0, 0.0)], _, _, _).

test(the_latest_ray_must_agree, fail) :-
    rays_to(2.0, 0.5, [2-0.0-0.0, 3-0.3-(-0.4), 4-0.6-0.4], Rays),
    ray_to(5, 0.1, 0.0, 1.0, -1.5, Wrong),
    append(Rays, [Wrong], WithLatestWrong),
    rays:triangulate(WithLatestWrong, _, _, _).

test(a_crossing_nearer_than_the_reach_is_no_fix, fail) :-
    rays_to(0.3, 0.1, [2-0.0-0.0, 3-0.1-(-0.2), 4-0.1-0.3], Rays),
    rays:triangulate(Rays, _, _, _).

test(not_a_list, error(type_error(list, nope))) :-
    rays:triangulate(nope, _, _, _).

test(the_fix_moves_onto_the_latest_ray, Cm == 200-50) :-
    rays_to(2.0, 0.5, [2-0.0-0.0, 3-0.3-(-0.4), 4-0.6-0.4], Rays),
    rays:fix_on_latest_ray(Rays, TX, TY, _),
    cm(TX, CX), cm(TY, CY), Cm = CX-CY.

:- end_tests(triangulation).

:- begin_tests(geometry).

cm(Metres, Cm) :- Cm is round(Metres * 100).

test(least_squares_of_two_lines_is_their_crossing, Cm == 100-100) :-
    rays:least_squares([ray(1, 0.0, 1.0, 0.0), ray(2, 1.0, 0.0, 90.0)], X, Y),
    cm(X, CX), cm(Y, CY), Cm = CX-CY.

test(least_squares_of_parallel_lines_fails, fail) :-
    rays:least_squares([ray(1, 0.0, 1.0, 0.0), ray(2, 0.0, 2.0, 0.0)], _, _).

test(a_point_in_a_ray_s_frame, Cm == 100-(-50)) :-
    rays:ray_offset(0.0, 0.0, 90.0, 0.5, 1.0, Along, Across),
    cm(Along, A), cm(Across, C), Cm = A-C.

test(bearing_to_a_position, B == 45.0) :-
    rays:bearing_to(at(1.0, 1.0, []), 0.0, 0.0, B0),
    B is round(B0 * 1000) / 1000.0.

test(bearing_along_a_direction, B == 25.0) :-
    rays:bearing_to(along(25.0), 3.0, 4.0, B).

test(angle_diff_wraps_into_minus_180_to_180, Ds == [-170, 180, 10, -90]) :-
    maplist([A-B, D]>>( rays:angle_diff(A, B, D0), D is round(D0) ),
            [170-(-20), -180-0, 5-(-5), 270-0], Ds).

:- end_tests(geometry).
