/** <module> Ways round the posts of reached targets, and round home

Two pieces of a mission's geometry for beliefs.pl, on terms only (no
state, no I/O):

  - a reached target's post is an obstacle the sonars hardly see (its
    bands are above their plane, its pole 3 cm wide): steer_clear/6 turns
    a step whose way passes within post_clearance_m of one so that it
    passes beside it;
  - home has nothing to look at, and the odometry's idea of it is off by
    what the drift correction missed: arrived where it believes home is,
    the robot searches round that place on rings of 0.5, 1.3, 2.1 and
    2.9 m (home_aim/8, ring_point/5).

Positions are odometry metres, headings degrees counter-clockwise.
*/

:- module(ways,
          [ steer_clear/6,          % +X, +Y, +Posts, +Heading0, -Heading, -Passing
            home_aim/8,             % +HX, +HY, +CX, +CY, +Waypoint0, -AX, -AY, -Waypoint
            ring_point/5            % +HX, +HY, +I, -PX, -PY
          ]).

:- use_module(library(lists)).
:- use_module(rays, [passes_near/7, angle_diff/3]).

%!  parameter(?Name, ?Value) is nondet.
%
%   The numbers of the ways, with their units and why.
parameter(post_clearance_m, 0.4).       % post radius 0.1 + half the body 0.15 + margin
parameter(step_m, 0.6).                 % as far as one step goes (forward_Qbo 0.3 m,
                                        % search_Qbo's corridor to 0.4 m), with margin
parameter(home_arrived_m, 0.3).         % this near the believed home: search round it
parameter(first_ring_m, 0.5).
parameter(ring_spacing_m, 0.8).         % the reach (0.5 m) sweeps 1 m: rings overlap
parameter(ring_point_spacing_m, 0.8).   % points along a ring
parameter(waypoint_reached_m, 0.25).

%!  steer_clear(+X, +Y, +Posts, +Heading0, -Heading, -Passing) is det.
%
%   Heading0 and Passing = none, unless the next step from (X, Y) along it
%   passes within post_clearance_m of one of Posts (post(Name, PX, PY)
%   terms): then Passing is the nearest such post, and Heading the nearer
%   to Heading0 of the two headings that pass beside it (square to it
%   when the robot is already that near).  The nearer one, so that turn
%   after turn the robot keeps to one side.
steer_clear(X, Y, Posts, Heading0, Heading, Passing) :-
    must_be(list, Posts),
    findall(D-post(Name, PX, PY),
            ( member(post(Name, PX, PY), Posts),
              in_the_way(X, Y, Heading0, PX, PY),
              D is sqrt((PX - X)**2 + (PY - Y)**2) ),
            Blocking),
    (   keysort(Blocking, [Distance-post(Name, PX, PY)|_])
    ->  Bearing is atan2(PY - Y, PX - X) * 180 / pi,
        parameter(post_clearance_m, Clear),
        (   Distance =< Clear
        ->  Off = 90.0
        ;   Off is asin(Clear / Distance) * 180 / pi
        ),
        Right is Bearing - Off,
        Left is Bearing + Off,
        angle_diff(Right, Heading0, ToRight),
        angle_diff(Left, Heading0, ToLeft),
        (   abs(ToRight) =< abs(ToLeft)
        ->  Heading = Right
        ;   Heading = Left
        ),
        Passing = post(Name, PX, PY)
    ;   Heading = Heading0,
        Passing = none
    ).

%!  in_the_way(+X, +Y, +Heading, +PX, +PY) is semidet.
%
%   A step from (X, Y) along Heading would pass within post_clearance_m
%   of the point (PX, PY) ahead (a step away from a post behind cannot).
in_the_way(X, Y, Heading, PX, PY) :-
    parameter(post_clearance_m, Clear),
    parameter(step_m, Step),
    passes_near(X, Y, Heading, PX, PY, Step, Clear).

%!  home_aim(+HX, +HY, +CX, +CY, +Waypoint0, -AX, -AY, -Waypoint) is det.
%
%   Where to head for from the corrected position (CX, CY), home being at
%   (HX, HY): home itself (Waypoint = none) while the search round it has
%   not begun (Waypoint0 = none) and the robot is farther than
%   home_arrived_m from it; from then on the points of the rings round it,
%   in turn: Waypoint is the index of the point aimed at (ring_point/5),
%   the next one once the robot is within waypoint_reached_m of
%   Waypoint0's.
home_aim(HX, HY, CX, CY, none, HX, HY, none) :-
    parameter(home_arrived_m, Arrived),
    sqrt((HX - CX)**2 + (HY - CY)**2) > Arrived,
    !.
home_aim(HX, HY, CX, CY, Waypoint0, AX, AY, I) :-
    (   Waypoint0 == none
    ->  I0 = 0
    ;   I0 = Waypoint0
    ),
    ring_point(HX, HY, I0, PX, PY),
    parameter(waypoint_reached_m, Near),
    (   sqrt((PX - CX)**2 + (PY - CY)**2) < Near
    ->  I is I0 + 1
    ;   I = I0
    ),
    ring_point(HX, HY, I, AX, AY).

%!  ring_point(+HX, +HY, +I, -PX, -PY) is det.
%
%   The I-th point (from 0) of the rings round (HX, HY): ring k (from 0)
%   has radius first_ring_m + k * ring_spacing_m and as many points as keep
%   them ring_point_spacing_m apart; after the fourth ring, the first again.
ring_point(HX, HY, I, PX, PY) :-
    must_be(integer, I),
    parameter(first_ring_m, First),
    parameter(ring_spacing_m, Spacing),
    parameter(ring_point_spacing_m, Apart),
    findall(R-J-Count,
            ( between(0, 3, K),
              R is First + K * Spacing,
              Count is ceiling(2 * pi * R / Apart),
              between(1, Count, J) ),
            Points),
    length(Points, All),
    Index is I mod All,
    nth0(Index, Points, R-J-Count),
    Angle is 2 * pi * J / Count,
    PX is HX + R * cos(Angle),
    PY is HY + R * sin(Angle).
