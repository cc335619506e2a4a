/*  drift.plt -- plunit tests for drift.pl: odometry drift fitted to rays.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/drift.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.
*/

:- use_module(library(plunit)).
:- use_module(library(yall)).
:- use_module(library(apply)).

%   drifting(+K, -Path, -Seen): truly along x, 0.3 m a block, a post at
%   (3, 1) seen from every block; the odometry turns K degrees a metre.
drifting(K, Path, Seen) :-
    numlist(1, 10, Blocks),
    foldl({K}/[I, S-X-Y, X0-Y0, X-Y]>>( S is I * 0.3,
                                         X is X0 + 0.3 * cos(K * S * pi / 180),
                                         Y is Y0 + 0.3 * sin(K * S * pi / 180) ),
          Blocks, Path0, 0.0-0.0, _),
    Path = [0.0-0.0-0.0|Path0],
    findall(S-D, ( member(I, Blocks), S is I * 0.3,
                   D is atan2(1.0, 3.0 - S) * 180 / pi + K * S ), Seen).

:- begin_tests(drift).

test(the_drift_is_fitted_to_the_rays, K-Rays == 2.0-10) :-
    drifting(2.0, Path, Seen),
    drift:best_drift(Path, [red-Seen], K, Rays, _).

test(no_drift_is_fitted_as_none, K == 0.0) :-
    drifting(0.0, Path, Seen),
    drift:best_drift(Path, [red-Seen], K, _, _).

test(too_few_rays_count_for_nothing, K-Rays == -10.0-0) :-
    drifting(2.0, Path, [S1, S2|_]),
    drift:best_drift(Path, [red-[S1, S2]], K, Rays, _).

test(no_drift_leaves_the_path_as_it_is, Corrected == Path) :-
    Path = [0.0-0.0-0.0, 0.5-0.5-0.0, 1.0-0.5-0.5],
    drift:corrected_path(Path, 0.0, Corrected0),
    maplist([S-X-Y, S-RX-RY]>>( RX is round(X * 1000) / 1000.0,
                                RY is round(Y * 1000) / 1000.0 ), Corrected0, Corrected).

test(a_step_is_turned_back_by_the_drift_so_far, Y == 0.0) :-
    % 90 degrees a metre: after 1 m the odometry's step along y was truly along x
    drift:corrected_path([0.0-0.0-0.0, 1.0-0.0-1.0], 90.0, [_, _-_-Y0]),
    Y is round(Y0 * 1000) / 1000.0.

:- end_tests(drift).
