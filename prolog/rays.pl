/** <module> Where sightings meet: rays, their crossings and a consensus fix

The geometry of beliefs.pl, on terms only (no state, no I/O).  A
sighting is a ray ray(N, X, Y, Dir): on turn N the robot stood at
odometry (X, Y) (metres) and saw the target in the absolute direction
Dir (degrees, counter-clockwise from the odometry's x axis).  A target
stands still, so the rays of the target meet in one point; a red
distractor taken for the target once gives a ray that meets the others
nowhere.  triangulate/4 finds the point that most rays agree on, and
fix_on_latest_ray/4 moves it onto the latest ray (odometry drifts, and
the direction just seen is worth more than where older rays cross).

    ?- rays:triangulate([ray(2, 0.0, 0.0, 5.71), ray(3, 0.3, -0.2, 11.3),
                         ray(4, 0.3, 0.4, -5.9)], X, Y, Turns).
*/

:- module(rays,
          [ triangulate/4,          % +Rays, -TX, -TY, -Turns
            fix_on_latest_ray/4,    % +Rays, -TX, -TY, -Turns
            least_squares/3,        % +Rays, -TX, -TY
            ray_offset/7,           % +X, +Y, +D, +PX, +PY, -Along, -Across
            passes_near/7,          % +X, +Y, +D, +PX, +PY, +Reach, +Clear
            bearing_to/4,           % +Belief, +X, +Y, -Bearing
            angle_diff/3            % +A, +B, -Diff
          ]).

:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(yall)).

%!  parameter(?Name, ?Value) is nondet.
%
%   The numbers of the geometry, with their units and why.
parameter(min_ray_angle_deg, 3).        % nearer parallel: range error over 10 % (0.2 deg bearings)
parameter(agree_m, 0.35).               % a ray passing this near a point sees it
parameter(min_agreeing_rays, 3).        % two rays always cross: a third must agree
parameter(reach_m, 0.5).                % the scenarios' reach distance: the target is
                                        % never nearer than this to where the robot was
parameter(max_target_range_m, 6.0).     % farther than any target seen: a bad fix

%!  fix_on_latest_ray(+Rays, -TX, -TY, -Turns) is semidet.
%
%   The rays' fix, moved onto the latest ray at the fix's range along it:
%   odometry drifts (a scrape turns the body, not the wheels), and a
%   direction just seen is worth more than where older rays cross.
fix_on_latest_ray(Rays, TX, TY, Turns) :-
    triangulate(Rays, FX, FY, Turns),
    last(Rays, ray(_, LX, LY, Dir)),
    ray_offset(LX, LY, Dir, FX, FY, Range, _),
    parameter(reach_m, Reach),
    Range > Reach,
    TX is LX + Range * cos(Dir * pi / 180),
    TY is LY + Range * sin(Dir * pi / 180).

%!  triangulate(+Rays, -TX, -TY, -Turns) is semidet.
%
%   The point most rays agree on: for every pair of rays far enough from
%   parallel, their crossing ahead of both; the crossing that most rays
%   pass near wins (on a tie, the most recent pair), and the position is
%   then fitted by least squares to the rays that agree with it.  Turns
%   are those rays' turns.  Fails unless at least three rays, the latest
%   among them, agree.
triangulate(Rays, TX, TY, Turns) :-
    must_be(list, Rays),
    findall(Support-Latest-point(PX, PY),
            ( crossing(Rays, PX, PY, Latest),
              supporters(Rays, PX, PY, Agree),
              length(Agree, Support)
            ),
            Candidates),
    max_member(Support-_-point(BX, BY), Candidates),
    parameter(min_agreeing_rays, Enough),
    Support >= Enough,                      % a third ray confirms the crossing
    supporters(Rays, BX, BY, Agreeing),
    last(Rays, Latest),
    memberchk(Latest, Agreeing),            % the latest look has the last word
    least_squares(Agreeing, TX, TY),
    maplist([ray(N, _, _, _), N]>>true, Agreeing, Turns).

%!  crossing(+Rays, -PX, -PY, -Latest) is nondet.
%
%   PX, PY is where two of the rays cross, ahead of both and within
%   range; Latest is the later of their turns.
crossing(Rays, PX, PY, Latest) :-
    append(_, [ray(_, X1, Y1, D1)|Later], Rays),
    member(ray(N2, X2, Y2, D2), Later),
    angle_diff(D1, D2, Apart),
    parameter(min_ray_angle_deg, Min),
    abs(Apart) >= Min,
    ray_crossing(X1, Y1, D1, X2, Y2, D2, S1, S2),
    parameter(reach_m, Reach),
    S1 > Reach, S2 > Reach,                 % nearer, the episode would have ended
    parameter(max_target_range_m, Far),
    S1 < Far, S2 < Far,
    PX is X1 + S1 * cos(D1 * pi / 180),
    PY is Y1 + S1 * sin(D1 * pi / 180),
    Latest = N2.

%!  ray_crossing(+X1, +Y1, +D1, +X2, +Y2, +D2, -S1, -S2) is semidet.
%
%   The two rays cross at distance S1 along the first and S2 along the
%   second (Cramer's rule; fails for parallel rays).
ray_crossing(X1, Y1, D1, X2, Y2, D2, S1, S2) :-
    A1 is D1 * pi / 180, A2 is D2 * pi / 180,
    Ux is cos(A1), Uy is sin(A1), Vx is cos(A2), Vy is sin(A2),
    Det is Ux * (-Vy) - Uy * (-Vx),
    abs(Det) > 1.0e-9,
    Bx is X2 - X1, By is Y2 - Y1,
    S1 is (Bx * (-Vy) - By * (-Vx)) / Det,
    S2 is (Ux * By - Uy * Bx) / Det.

%!  supporters(+Rays, +PX, +PY, -Agreeing) is det.
%
%   The rays that pass within agree_m of the point, ahead of their origin.
supporters(Rays, PX, PY, Agreeing) :-
    parameter(agree_m, Near),
    include({PX, PY, Near}/[ray(_, X, Y, D)]>>( ray_offset(X, Y, D, PX, PY, Along, Across),
                                                Along > 0, abs(Across) =< Near ),
            Rays, Agreeing).

%!  ray_offset(+X, +Y, +D, +PX, +PY, -Along, -Across) is det.
%
%   The point's coordinates in the frame of the ray from (X, Y) along D
%   (degrees): how far along it, how far beside it (metres, left positive).
ray_offset(X, Y, D, PX, PY, Along, Across) :-
    A is D * pi / 180,
    Dx is PX - X, Dy is PY - Y,
    Along is Dx * cos(A) + Dy * sin(A),
    Across is -Dx * sin(A) + Dy * cos(A).

%!  passes_near(+X, +Y, +D, +PX, +PY, +Reach, +Clear) is semidet.
%
%   A way of Reach metres from (X, Y) along D passes within Clear of the
%   point (PX, PY) ahead (a way away from a point behind cannot).
passes_near(X, Y, D, PX, PY, Reach, Clear) :-
    ray_offset(X, Y, D, PX, PY, Along, Across),
    abs(Across) < Clear,
    Along > 0,
    Along < Reach + Clear.

%!  least_squares(+Rays, -TX, -TY) is semidet.
%
%   The point nearest to all the rays' lines: sum over rays of n n^T x =
%   sum of n n^T p, n a ray's normal, p its origin.  Fails when the lines
%   are (near) parallel.
least_squares(Rays, TX, TY) :-
    foldl(normal_equations, Rays, 0.0-0.0-0.0-0.0-0.0, A-B-C-E-F),
    Det is A * C - B * B,
    abs(Det) > 1.0e-9,
    TX is (E * C - B * F) / Det,
    TY is (A * F - B * E) / Det.

%!  normal_equations(+Ray, +Sums0, -Sums) is det.
%
%   Add one ray's line to the sums of least_squares/3.
normal_equations(ray(_, X, Y, D), A0-B0-C0-E0-F0, A-B-C-E-F) :-
    R is D * pi / 180,
    Nx is -sin(R), Ny is cos(R),
    P is Nx * X + Ny * Y,
    A is A0 + Nx * Nx, B is B0 + Nx * Ny, C is C0 + Ny * Ny,
    E is E0 + Nx * P, F is F0 + Ny * P.

%!  bearing_to(+Belief, +X, +Y, -Bearing) is det.
%
%   The absolute direction (degrees) from (X, Y) toward what is believed:
%   at(TX, TY, _), a position, or along(Dir), a direction.
bearing_to(at(TX, TY, _), X, Y, Bearing) :-
    Bearing is atan2(TY - Y, TX - X) * 180 / pi.
bearing_to(along(Dir), _X, _Y, Dir).

%!  angle_diff(+A, +B, -Diff) is det.
%
%   A - B in degrees, in (-180, 180].
angle_diff(A, B, Diff) :-
    D0 is A - B,
    D1 is D0 - 360 * round(D0 / 360),
    (   D1 =< -180
    ->  Diff is D1 + 360
    ;   Diff = D1
    ).
