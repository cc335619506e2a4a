/** <module> Odometry drift, fitted to where a target's rays meet

A wheel radius believed 1 % wrong turns the odometry's heading by some 3
degrees a metre of travel, 30 degrees over a mission, and home would be
missed by metres.  A target stands still, so its rays should meet in one
point: with the path and the rays turned back by a drift of K degrees a
metre, they meet best at the true K.  best_drift/5 tries K from -10 to
10 by 0.25 and keeps the best.  Terms only (no state, no I/O): beliefs.pl
keeps the path and the sightings and asks.

A path is a list of S-X-Y, one per sensor block: S the odometry path
length so far (metres), (X, Y) the odometry position.  A target's
sightings are S-Dir: seen along the absolute direction Dir (degrees) when
the path was S long.
*/

:- module(drift,
          [ best_drift/5,           % +Path, +Sightings, -K, -Rays, -Corrected
            corrected_path/3        % +Path, +K, -Corrected
          ]).

:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(yall)).
:- use_module(rays, [least_squares/3, angle_diff/3]).

%!  parameter(?Name, ?Value) is nondet.
%
%   The numbers of the fit, with their units and why.
parameter(drift_max_deg_per_m, 10).     % 1 % per wheel is some 3 deg/m: 3 sd and more
parameter(drift_step_deg_per_m, 0.25).
parameter(drift_min_rays, 3).           % a target's rays must be this many to count

%!  best_drift(+Path, +Sightings, -K, -Rays, -Corrected) is det.
%
%   The drift K (degrees a metre) whose turned-back path and rays meet
%   best: the least sum of squared misses of each target's least-squares
%   point, over the targets of Sightings (Target-[S-Dir, ...] pairs) with
%   drift_min_rays rays or more; Rays is how many rays counted.  On a
%   tie, the lowest K: when no ray counted (Rays 0), every cost is 0 and
%   K is the grid's lowest, -10.  Corrected is Path corrected by K
%   (corrected_path/3).
best_drift(Path, Sightings, Best, Rays, Corrected) :-
    must_be(list, Path),
    must_be(list, Sightings),
    parameter(drift_max_deg_per_m, Max),
    parameter(drift_step_deg_per_m, Step),
    Steps is round(Max / Step),
    findall(Cost-K,
            ( Low is -Steps,
              between(Low, Steps, I),
              K is I * Step,
              corrected_path(Path, K, Tried),
              rays_cost(Sightings, Tried, K, Cost, _) ),
            Costs),
    keysort(Costs, [_-Best|_]),
    corrected_path(Path, Best, Corrected),
    rays_cost(Sightings, Corrected, Best, _, Rays).

%!  corrected_path(+Path, +K, -Corrected) is det.
%
%   The odometry path (S-X-Y per block) as S-CX-CY with each step turned
%   back by K degrees a metre of the path before it.
corrected_path([S0-X0-Y0|Path], K, [S0-X0-Y0|Corrected]) :-
    foldl(correct_step(K), Path, Corrected, S0-X0-Y0-X0-Y0, _).

%!  correct_step(+K, +Point, -Corrected, +Previous, -Next) is det.
%
%   One block of corrected_path/3: the odometry step from the previous
%   point, turned back by K degrees a metre of the path up to it, added to
%   the previous corrected point (foldl/4's state: S-X-Y-CX-CY).
correct_step(K, S-X-Y, S-CX-CY, _-PX-PY-PCX-PCY, S-X-Y-CX-CY) :-
    Back is -K * S * pi / 180,
    DX is X - PX, DY is Y - PY,
    CX is PCX + DX * cos(Back) - DY * sin(Back),
    CY is PCY + DX * sin(Back) + DY * cos(Back).

%!  rays_cost(+Sightings, +Corrected, +K, -Cost, -Rays) is det.
%
%   How badly each target's rays, from the corrected path and turned back
%   by K, miss their least-squares point: the sum of the squared angles
%   (degrees) between each ray and the direction to that point (angles:
%   the eye's error is one of bearing, whatever the range), over the
%   targets with drift_min_rays rays or more.
rays_cost(Sightings, Corrected, K, Cost, Rays) :-
    foldl(target_cost(Corrected, K), Sightings, 0.0-0, Cost-Rays).

%!  target_cost(+Corrected, +K, +TargetSightings, +Sums0, -Sums) is det.
%
%   Add one target's squared angular misses and its number of rays to the
%   sums Cost-Rays (nothing for a target with too few rays).
target_cost(Corrected, K, _Target-Seen, Cost0-Rays0, Cost-Rays) :-
    findall(ray(0, CX, CY, Dir),
            ( member(S-Along, Seen),
              memberchk(S-CX-CY, Corrected),
              Dir is Along - K * S ),
            TargetRays),
    length(TargetRays, N),
    (   parameter(drift_min_rays, Min),
        N >= Min,
        least_squares(TargetRays, TX, TY)
    ->  foldl({TX, TY}/[ray(_, RX, RY, D), C0, C1]>>(
                  Toward is atan2(TY - RY, TX - RX) * 180 / pi,
                  angle_diff(D, Toward, Miss),
                  C1 is C0 + Miss ** 2 ),
              TargetRays, 0.0, Misses),
        Cost is Cost0 + Misses,
        Rays is Rays0 + N
    ;   Cost = Cost0,
        Rays = Rays0
    ).
