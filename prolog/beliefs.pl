/** <module> A decision program with beliefs from past perceptions

The paper's future work, "utilizing beliefs gained by past perceptions",
on the paper's own terms: the same protocol v1 (../shared/PROTOCOL.md),
the same atomic actions, the same turn structure as decide.pl (a sensor
block, maybe a look, one operator).  What differs is what the program
keeps between turns and reasons over:

  - every sighting of the target, as a ray: where the robot stood
    (odometry X, Y) and the absolute direction the target was seen in;
  - the target's position, triangulated from three or more sightings
    from different places whose rays agree (a consensus: a sighting that
    disagrees with the others, say a red distractor seen once, is left
    out), kept on the latest ray at the range they agree on;
  - how many turns ago the target was last seen, and how many looks in a
    row failed where the believed target should have been in view.
Obstacles are not remembered: search_Qbo chooses its way round them in
the server, from what the sonars see.

The rules, in the order they are tried (choose/6):

  1. target in sight: go toward it, as the paper does; unless this
     sighting disagrees with the position the earlier ones agree on (the
     eye takes a red distractor for the target now and then): then toward
     that position;
  2. target out of sight, position believed: turn toward the believed
     position (forward_Qbo turns in place first, so the camera then
     faces it), instead of the paper's initial direction;
  3. out of sight, only seen along one line: go in the direction it was
     last seen in;
  4. never seen: the initial direction, as the paper does;
  and before 2-4, out of sight for five turns (about 1.5 m): turn round, so
  that the next look covers what the robot has passed.

A believed target more than 95 degrees off the heading cannot come into
view (looking_Qbo moves the head +-66 degrees, the camera sees +-31): the
program does not look then, it turns first.  Two kinds of evidence drop a
believed position: three looks in a row that should have seen it and did
not, and standing on it (the episode would have ended at the target).

Missions (PROTOCOL.md, Missions; the paper's "multiple goals"):
mission(Host, Port, Goals) plays the goals in order, one connection
each, and keeps across them what one goal cannot know by itself:

  - home, the odometry position of the mission's first sensor block (the
    odometry runs on across goals: it is never zeroed between them);
  - every target's sightings, filed under its name when its goal ends and
    taken up again if the mission comes back to it (the turns are counted
    across the whole mission, so old and new rays stay in order);
  - where each reached target's post stands (its fix, else 0.65 m along
    its last sighting): a post is an obstacle the sonars hardly see (its
    bands are above their plane, its pole 3 cm wide), so every later step
    whose way passes within 0.4 m of one is turned to pass beside it.
  - how fast its odometry heading drifts as it drives (degrees a metre): a
    wheel radius believed 1 % wrong turns the believed heading by some 3
    degrees a metre of travel, 30 degrees over a mission, and home would
    be missed by metres.  Every sighting is kept with where the robot was
    and how far it had driven; a target stands still, so its rays should
    meet in one point.  With the path and the rays turned back by a drift
    of K degrees a metre, they meet best at the true K: the program tries
    K from -10 to 10 by 0.25 when home is the goal, keeps the best, and
    from then on tracks where it is with each odometry step turned back by
    the drift accumulated so far.
A goal `home` has nothing to look at (looking_Qbo answers false there):
the program does not look, and heads for home along that corrected
track, round obstacles as the paper goes round them.  Arrived where it
believes home is, and the goal not over (the correction is not exact),
it searches round that place, on rings of 0.5, 1.3, 2.1 and 2.9 m: the
goal ends when the robot passes within reach of the true home.

The log is decide.pl's (the Fig. 4 lines) plus one line a turn saying what
the program believes and why it chose its operator:

    belief: target at (2.03, 0.41) from 3 sightings, last seen 2 turns ago; \
    heading 11.4: lost sight, toward the triangulated target

Run it as decide.pl runs, or on a mission:

    $ swipl -g 'top(localhost,50001)' -t halt prolog/beliefs.pl
    $ swipl -g 'mission(localhost,50001,[red,blue,home])' -t halt prolog/beliefs.pl
*/

:- module(beliefs,
          [ top/2,                  % +Host, +Port
            mission/3,              % +Host, +Port, +Goals
            run_top/3,              % +Host, +Port, -Error (for pyswip)
            run_mission/4           % +Host, +Port, +Goals, -Error (for pyswip)
          ]).

:- use_module(qbo_wire).
:- use_module(library(lists)).
:- use_module(library(apply)).

:- dynamic
    turn/1,                 % turn(N): the current turn, counted across a mission
    initial_state/3,        % initial_state(D, X, Y): this goal's first sensor block
    home/2,                 % home(X, Y): the mission's first sensor block's position
    filed_sightings/3,      % filed_sightings(Target, Sightings, LastSeen): a past goal's
    current_goal/1,         % current_goal(Goal): the goal being played
    goal_started/1,         % goal_started(N): the turn of this goal's first block
    post/3,                 % post(Target, X, Y): where a reached target stands
    track/5,                % track(X, Y, S, CX, CY): the last block's odometry, the
                            % odometry path length S, the position corrected for drift
    path_point/3,           % path_point(S, X, Y): every block's odometry, in order
    ray_at/3,               % ray_at(Target, S, Dir): every sighting, at path length S
    drift_estimate/2,       % drift_estimate(K, Rays): deg/m, fitted to that many rays
    home_waypoint/1,        % home_waypoint(I): searching round home, at its I-th point
    sighting/4,             % sighting(N, X, Y, Dir): turn N, seen from (X, Y) along Dir
    last_seen/1,            % last_seen(N): the turn of the latest sighting
    contradicted/1,         % contradicted(K): looks in a row that missed the belief
    turned_round/1.         % turned_round(N): the turn of the latest look-behind

%!  parameter(?Name, ?Value) is nondet.
%
%   The numbers of the rules, with their units and why.
parameter(view_half_width_deg, 95).     % head +-66 + camera +-31 (QBO_FACTS.md), less 2
parameter(min_ray_angle_deg, 3).        % nearer parallel: range error over 10 % (0.2 deg bearings)
parameter(agree_m, 0.35).               % a ray passing this near a point sees it
parameter(min_agreeing_rays, 3).        % two rays always cross: a third must agree
parameter(reach_m, 0.5).                % the scenarios' reach distance: the target is
                                        % never nearer than this to where the robot was
parameter(visited_m, 0.3).              % standing this near a fix refutes it (by 0.2 m)
parameter(recent_sightings, 4).         % odometry drifts (scrapes): only recent rays agree
parameter(max_target_range_m, 6.0).     % farther than any target seen: a bad fix
parameter(contradict_range_m, 0.7).     % nearer than this a look may miss the target
parameter(contradict_within_deg, 60).   % a look surely covers this much of the heading
parameter(contradictions_to_drop, 3).   % failed looks in a row that drop a belief
parameter(lost_turns_to_look_behind, 5).    % about 1.5 m without the target in view
parameter(post_clearance_m, 0.4).       % post radius 0.1 + half the body 0.15 + margin
parameter(post_range_m, 0.65).          % a post from its last sighting: the reaching
                                        % step (0.3 m) then ended within 0.5 m of it
parameter(step_m, 0.6).                 % as far as one step goes (forward_Qbo 0.3 m,
                                        % search_Qbo's corridor to 0.4 m), with margin
parameter(drift_max_deg_per_m, 10).     % 1 % per wheel is some 3 deg/m: 3 sd and more
parameter(drift_step_deg_per_m, 0.25).
parameter(drift_min_rays, 3).           % a target's rays must be this many to count
parameter(home_arrived_m, 0.3).         % this near the believed home: search round it
parameter(first_ring_m, 0.5).
parameter(ring_spacing_m, 0.8).         % the reach (0.5 m) sweeps 1 m: rings overlap
parameter(ring_point_spacing_m, 0.8).   % points along a ring
parameter(waypoint_reached_m, 0.25).


                 /*******************************
                 *            TOP LEVEL         *
                 *******************************/

%!  top(+Host, +Port) is det.
%
%   Forget any earlier episode, then play the goal against the
%   atomic-action server at Host:Port, as decide.pl's top/2 does.
top(Host, Port) :-
    initialize,
    qbo_episode(Host, Port, turns).

%!  mission(+Host, +Port, +Goals) is det.
%
%   Play the goals of a mission in order, one connection each (PROTOCOL.md,
%   Missions), keeping home and the targets' sightings across them.  Goals
%   is a list of target names and `home`.  A goal the server ended
%   unreached ends the mission: the next goal's connection is refused, and
%   that is the error raised.
mission(Host, Port, Goals) :-
    must_be(list(atom), Goals),
    initialize,
    forall(member(Goal, Goals), play_goal(Host, Port, Goal)).

%!  play_goal(+Host, +Port, +Goal) is det.
play_goal(Host, Port, Goal) :-
    begin_goal(Goal),
    format("goal: ~w~n", [Goal]),
    qbo_episode(Host, Port, turns),
    file_sightings(Goal).

%!  begin_goal(+Goal) is det.
%
%   Forget what belonged to the goal before (its initial state, its
%   looks), take up the sightings filed under Goal's name, if any.
begin_goal(Goal) :-
    retractall(current_goal(_)),
    assertz(current_goal(Goal)),
    retractall(initial_state(_, _, _)),
    retractall(sighting(_, _, _, _)),
    retractall(last_seen(_)),
    retractall(turned_round(_)),
    set_contradicted(0),
    (   retract(filed_sightings(Goal, Sightings, LastSeen))
    ->  forall(member(S, Sightings), assertz(S)),
        forall(member(L, LastSeen), assertz(L))
    ;   true
    ).

%!  file_sightings(+Goal) is det.
%
%   Keep the goal's sightings under its name, for a later goal to it, and
%   where its post stands, for every later goal to keep clear of.
file_sightings(Goal) :-
    findall(sighting(N, X, Y, D), sighting(N, X, Y, D), Sightings),
    findall(last_seen(N), last_seen(N), LastSeen),
    assertz(filed_sightings(Goal, Sightings, LastSeen)),
    retractall(post(Goal, _, _)),
    (   post_estimate(PX, PY)
    ->  assertz(post(Goal, PX, PY))
    ;   true
    ).

%!  post_estimate(-PX, -PY) is semidet.
%
%   Where the current goal's target stands: its fix, else post_range_m
%   along its last sighting.  Fails when it was never seen (home).
post_estimate(PX, PY) :-
    believed_target(0.0, 0.0, at(PX, PY, _)),
    !.
post_estimate(PX, PY) :-
    recent_sightings(Rays),
    last(Rays, ray(_, X, Y, D)),
    parameter(post_range_m, Range),
    PX is X + Range * cos(D * pi / 180),
    PY is Y + Range * sin(D * pi / 180).

%!  steer_clear(+X, +Y, +Heading0, -Heading) is det.
%
%   Heading0, unless the next step from (X, Y) along it passes within
%   post_clearance_m of a known post (another goal's target): then the
%   nearer to Heading0 of the two headings that pass beside the nearest
%   such post (square to it when the robot is already that near).  The
%   nearer one, so that turn after turn the robot keeps to one side.
steer_clear(X, Y, Heading0, Heading) :-
    findall(D-post(Name, PX, PY),
            ( post(Name, PX, PY),
              \+ current_goal(Name),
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
        format("belief: the ~w post at (~2f, ~2f) is in the way: heading ~1f -> ~1f~n",
               [Name, PX, PY, Heading0, Heading])
    ;   Heading = Heading0
    ).

%!  in_the_way(+X, +Y, +Heading, +PX, +PY) is semidet.
%
%   A step from (X, Y) along Heading would pass within post_clearance_m
%   of the point (PX, PY) ahead (a step away from a post behind cannot).
in_the_way(X, Y, Heading, PX, PY) :-
    ray_offset(X, Y, Heading, PX, PY, Along, Across),
    parameter(post_clearance_m, Clear),
    parameter(step_m, Step),
    abs(Across) < Clear,
    Along > 0,
    Along < Step + Clear.

%!  initialize is det.
%
%   Reset every belief, so that top/2 can run again in one session.
initialize :-
    retractall(turn(_)),
    retractall(initial_state(_, _, _)),
    retractall(home(_, _)),
    retractall(filed_sightings(_, _, _)),
    retractall(current_goal(_)),
    retractall(goal_started(_)),
    retractall(post(_, _, _)),
    retractall(track(_, _, _, _, _)),
    retractall(path_point(_, _, _)),
    retractall(ray_at(_, _, _)),
    retractall(drift_estimate(_, _)),
    retractall(home_waypoint(_)),
    assertz(track(0.0, 0.0, 0.0, 0.0, 0.0)),
    retractall(sighting(_, _, _, _)),
    retractall(last_seen(_)),
    retractall(contradicted(_)),
    retractall(turned_round(_)),
    assertz(turn(0)),
    assertz(contradicted(0)).

%!  turns(+In, +Out) is det.
%
%   One turn per sensor block until the server ends the episode.
turns(In, Out) :-
    qbo_read_block(In, Block),
    (   Block == end_of_file
    ->  true
    ;   qbo_log_block(Block),
        next_turn(N),
        update_track(Block),
        decide(N, Block, In, Out, Operator),
        qbo_send(Out, Operator),
        turns(In, Out)
    ).

%!  next_turn(-N) is det.
next_turn(N) :-
    retract(turn(N0)),
    N is N0 + 1,
    assertz(turn(N)).

%!  decide(+N, +Block, +In, +Out, -Operator) is det.
%
%   A goal's first block records its initial state (and the mission's first
%   block, home) and answers `none` (as the paper's program does); every
%   later one perceives, updates the beliefs, and chooses.  Toward home
%   there is nothing to look at: the odometry leads.
decide(N, sensors(D, X, Y, _), _In, _Out, none) :-
    \+ initial_state(_, _, _),
    !,
    assertz(initial_state(D, X, Y)),
    retractall(goal_started(_)),
    assertz(goal_started(N)),
    (   home(_, _)
    ->  true
    ;   assertz(home(X, Y))
    ).
decide(_N, sensors(_D, X, Y, Obj), _In, _Out, Operator) :-
    current_goal(home),
    !,
    (   drift_estimate(_, _)
    ->  true
    ;   estimate_drift
    ),
    home(HX, HY),
    track(_, _, S, CX, CY),
    drift(K, Samples),
    home_aim(HX, HY, CX, CY, AX, AY, What),
    % the way in the corrected frame, turned into the odometry's heading
    Toward is atan2(AY - CY, AX - CX) * 180 / pi + K * S,
    steer_clear(X, Y, Toward, Heading),
    operator(Obj, Heading, Operator),
    Distance is sqrt((HX - CX)**2 + (HY - CY)**2),
    format("belief: home ~2f m away, at (~2f, ~2f) from (~2f, ~2f) by odometry \c
            corrected for a drift of ~2f deg/m (~w sightings); heading ~1f: ~w~n",
           [Distance, HX, HY, CX, CY, K, Samples, Heading, What]).
decide(N, sensors(D, X, Y, Obj), In, Out, Operator) :-
    drop_a_belief_the_path_contradicts(X, Y),
    (   believed_target(X, Y, Belief),
        Belief = at(_, _, _),
        bearing_to(Belief, X, Y, Bearing),
        out_of_view(D, Bearing)
    ->  Looked = not_looked(Bearing)
    ;   qbo_look(In, Out, Found, Seen),
        Looked = looked(Found, Seen),
        perceive(Found, Seen, N, D, X, Y, Obj)
    ),
    choose(Looked, N, D, X, Y, Chosen-Why),
    log_belief(N, X, Y, Chosen, Why),
    steer_clear(X, Y, Chosen, Heading),
    operator(Obj, Heading, Operator).

                 /*******************************
                 *      ODOMETRY AND DRIFT      *
                 *******************************/

%!  home_aim(+HX, +HY, +CX, +CY, -AX, -AY, -What) is det.
%
%   Where to head for, from the corrected position (CX, CY): home, until
%   the robot is within home_arrived_m of where it believes home is; from
%   then on the points of rings round it, in turn (What says which).
home_aim(HX, HY, CX, CY, HX, HY, "toward home") :-
    \+ home_waypoint(_),
    parameter(home_arrived_m, Arrived),
    sqrt((HX - CX)**2 + (HY - CY)**2) > Arrived,
    !.
home_aim(HX, HY, CX, CY, AX, AY, What) :-
    (   home_waypoint(I0)
    ->  true
    ;   I0 = 0,
        assertz(home_waypoint(0))
    ),
    ring_point(HX, HY, I0, PX, PY),
    parameter(waypoint_reached_m, Near),
    (   sqrt((PX - CX)**2 + (PY - CY)**2) < Near
    ->  I is I0 + 1,
        retractall(home_waypoint(_)),
        assertz(home_waypoint(I))
    ;   I = I0
    ),
    ring_point(HX, HY, I, AX, AY),
    format(string(What), "not home yet: searching round it, point ~w", [I]).

%!  ring_point(+HX, +HY, +I, -PX, -PY) is det.
%
%   The I-th point (from 0) of the rings round (HX, HY): ring k (from 0)
%   has radius first_ring_m + k * ring_spacing_m and as many points as keep
%   them ring_point_spacing_m apart; after the fourth ring, the first again.
ring_point(HX, HY, I, PX, PY) :-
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

%!  update_track(+Block) is det.
%
%   Extend the corrected track by the block's odometry step, turned back
%   by the drift accumulated over the path so far (the odometry and the
%   truth agree where the mission starts).
update_track(sensors(_, X, Y, _)) :-
    retract(track(X0, Y0, S0, CX0, CY0)),
    drift(K, _),
    DX is X - X0, DY is Y - Y0,
    Step is sqrt(DX**2 + DY**2),
    S is S0 + Step,
    Back is -K * S * pi / 180,
    CX is CX0 + DX * cos(Back) - DY * sin(Back),
    CY is CY0 + DX * sin(Back) + DY * cos(Back),
    assertz(track(X, Y, S, CX, CY)),
    assertz(path_point(S, X, Y)).

%!  drift(-K, -Rays) is det.
%
%   The odometry heading's drift in degrees a metre of travel, as
%   estimated (estimate_drift/0), else 0 from no rays.
drift(K, Rays) :-
    (   drift_estimate(K, Rays)
    ->  true
    ;   K = 0.0, Rays = 0
    ).

%!  estimate_drift is det.
%
%   Fit the drift to every target's sightings of the mission: the K whose
%   turned-back path and rays meet best (the least sum of squared misses of
%   each target's least-squares point), then track the position again
%   from the start with it.
estimate_drift :-
    \+ path_point(_, _, _),
    !,
    assertz(drift_estimate(0.0, 0)).
estimate_drift :-
    findall(S-X-Y, path_point(S, X, Y), Path),
    findall(T, ( ray_at(T, _, _), \+ current_goal(T) ), Ts0),
    sort(Ts0, Targets),
    parameter(drift_max_deg_per_m, Max),
    parameter(drift_step_deg_per_m, Step),
    Steps is round(Max / Step),
    findall(Cost-K,
            ( Low is -Steps,
              between(Low, Steps, I),
              K is I * Step,
              corrected_path(Path, K, Corrected),
              rays_cost(Targets, Corrected, K, Cost, _) ),
            Costs),
    keysort(Costs, [_-Best|_]),
    corrected_path(Path, Best, Corrected),
    rays_cost(Targets, Corrected, Best, _, Rays),
    retractall(drift_estimate(_, _)),
    (   Rays > 0
    ->  assertz(drift_estimate(Best, Rays))
    ;   assertz(drift_estimate(0.0, 0))
    ),
    drift(K, _),
    retract(track(X, Y, S, _, _)),
    last(Corrected, _-CX-CY),               % the latest block's, corrected
    assertz(track(X, Y, S, CX, CY)),
    format("belief: odometry drift ~2f deg/m, fitted to ~w sightings of the \c
            targets ~w~n", [K, Rays, Targets]).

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

%!  rays_cost(+Targets, +Corrected, +K, -Cost, -Rays) is det.
%
%   How badly each target's rays, from the corrected path and turned back
%   by K, miss their least-squares point: the sum of the squared angles
%   (degrees) between each ray and the direction to that point (angles:
%   the eye's error is one of bearing, whatever the range), over the
%   targets with drift_min_rays rays or more.
rays_cost(Targets, Corrected, K, Cost, Rays) :-
    foldl(target_cost(Corrected, K), Targets, 0.0-0, Cost-Rays).

%!  target_cost(+Corrected, +K, +Target, +Sums0, -Sums) is det.
%
%   Add one target's squared angular misses and its number of rays to the
%   sums Cost-Rays (nothing for a target with too few rays).
target_cost(Corrected, K, Target, Cost0-Rays0, Cost-Rays) :-
    findall(ray(0, CX, CY, Dir),
            ( ray_at(Target, S, Seen),
              memberchk(S-CX-CY, Corrected),
              Dir is Seen - K * S ),
            TargetRays),
    length(TargetRays, N),
    (   parameter(drift_min_rays, Min),
        N >= Min,
        least_squares(TargetRays, TX, TY)
    ->  foldl([ray(_, RX, RY, D), C0, C1]>>( Toward is atan2(TY - RY, TX - RX) * 180 / pi,
                                              angle_diff(D, Toward, Miss),
                                              C1 is C0 + Miss ** 2 ),
              TargetRays, 0.0, Misses),
        Cost is Cost0 + Misses,
        Rays is Rays0 + N
    ;   Cost = Cost0,
        Rays = Rays0
    ).

%!  operator(+Obj, +Heading, -Operator) is det.
%
%   As the paper's go_forward/4: around an obstacle in front, ahead
%   otherwise.
operator(1, Heading, search_Qbo(Heading)) :- !.
operator(_, Heading, forward_Qbo(Heading)).


                 /*******************************
                 *          PERCEIVING          *
                 *******************************/

%!  perceive(+Found, +Seen, +N, +D, +X, +Y, +Obj) is det.
%
%   Update the beliefs from a look on turn N.  A sighting is kept as a
%   ray.  A failed look where the believed target should have been in
%   view counts against that belief; enough of them in a row drop it.
perceive(true, Seen, N, _D, X, Y, _Obj) :-
    !,
    write('target found'), nl,
    track(_, _, S, _, _),
    (   current_goal(Target)
    ->  true
    ;   Target = target
    ),
    assertz(ray_at(Target, S, Seen)),
    assertz(sighting(N, X, Y, Seen)),
    retractall(last_seen(_)),
    assertz(last_seen(N)),
    set_contradicted(0).
perceive(false, _Seen, _N, D, X, Y, Obj) :-
    write('target not found'), nl,
    (   Obj == 0,
        believed_target(X, Y, at(TX, TY, Rays)),
        should_have_seen(D, X, Y, TX, TY)
    ->  contradicted(K0),
        K is K0 + 1,
        (   parameter(contradictions_to_drop, Drop),
            K >= Drop
        ->  drop_belief(Rays),
            set_contradicted(0)
        ;   set_contradicted(K)
        )
    ;   true
    ).

%!  should_have_seen(+D, +X, +Y, +TX, +TY) is semidet.
%
%   The believed target at (TX, TY) lies well inside the look from (X, Y)
%   heading D: near the heading and not so near that it fills the image.
should_have_seen(D, X, Y, TX, TY) :-
    bearing_to(at(TX, TY, _), X, Y, Bearing),
    angle_diff(Bearing, D, Off),
    parameter(contradict_within_deg, Within),
    abs(Off) =< Within,
    Distance is sqrt((TX - X)**2 + (TY - Y)**2),
    parameter(contradict_range_m, Near),
    Distance > Near.

%!  drop_belief(+Rays) is det.
%
%   Forget the sightings a contradicted position was made of (and older).
drop_belief(Rays) :-
    parameter(contradictions_to_drop, Drop),
    format("belief dropped: ~w looks in a row missed the target where \c
            the sightings of turns ~w put it~n", [Drop, Rays]),
    forget_sightings_until(Rays).

%!  forget_sightings_until(+Turns) is det.
%
%   Forget the sightings of a refuted belief, and every older one: older
%   rays have drifted more, and would only make the same belief again.
forget_sightings_until(Turns) :-
    max_list(Turns, Last),
    forall(( sighting(N, X, Y, D), N =< Last ),
           retract(sighting(N, X, Y, D))).

%!  drop_a_belief_the_path_contradicts(+X, +Y) is det.
%
%   The robot stands where it believes the target is, and the episode goes
%   on: the target is not within reach (the server would have ended the
%   episode), so the belief is wrong by more than reach_m - visited_m;
%   forget the sightings it was made of.
drop_a_belief_the_path_contradicts(X, Y) :-
    (   believed_target(X, Y, at(TX, TY, Rays)),
        parameter(visited_m, Near),
        sqrt((TX - X)**2 + (TY - Y)**2) < Near
    ->  format("belief dropped: the robot stands ~2f m from where the sightings \c
                of turns ~w put the target, and has not reached it~n",
               [sqrt((TX - X)**2 + (TY - Y)**2), Rays]),
        forget_sightings_until(Rays),
        set_contradicted(0)
    ;   true
    ).

%!  set_contradicted(+K) is det.
set_contradicted(K) :-
    retractall(contradicted(_)),
    assertz(contradicted(K)).


                 /*******************************
                 *           BELIEVING          *
                 *******************************/

%!  believed_target(+X, +Y, -Belief) is semidet.
%
%   What the program believes of the target, seen from (X, Y):
%   at(TX, TY, Turns) when the recent sightings of Turns (three or more,
%   the latest among them) agree on a position: the point on the latest
%   ray at the range they agree on; else along(Dir) for the direction of
%   the latest sighting.  Fails when the target was never seen (or every sighting
%   was dropped).
believed_target(_X, _Y, Belief) :-
    recent_sightings(Rays),
    Rays \== [],
    (   fix_on_latest_ray(Rays, TX, TY, Turns)
    ->  Belief = at(TX, TY, Turns)
    ;   last(Rays, ray(_, _, _, Dir)),
        Belief = along(Dir)
    ).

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

%!  recent_sightings(-Rays) is det.
%
%   The latest sightings, oldest first, as ray(N, X, Y, Dir) terms.
recent_sightings(Rays) :-
    findall(ray(N, X, Y, Dir), sighting(N, X, Y, Dir), All),
    latest(All, Rays).

%!  latest(+All, -Recent) is det.
%
%   The last recent_sightings of All (oldest first).
latest(All, Recent) :-
    parameter(recent_sightings, Keep),
    length(All, Count),
    Skip is max(0, Count - Keep),
    length(Old, Skip),
    append(Old, Recent, All).

%!  triangulate(+Rays, -TX, -TY, -Turns) is semidet.
%
%   The point most rays agree on: for every pair of rays far enough from
%   parallel, their crossing ahead of both; the crossing that most rays
%   pass near wins (on a tie, the most recent pair), and the position is
%   then fitted by least squares to the rays that agree with it.  Turns
%   are those rays' turns.  Fails unless at least three rays, the latest
%   among them, agree.
triangulate(Rays, TX, TY, Turns) :-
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
    include([ray(_, X, Y, D)]>>( ray_offset(X, Y, D, PX, PY, Along, Across),
                                 Along > 0, abs(Across) =< Near ),
            Rays, Agreeing).

%!  ray_offset(+X, +Y, +D, +PX, +PY, -Along, -Across) is det.
%
%   The point's coordinates in the ray's frame: how far along it, how
%   far beside it (metres).
ray_offset(X, Y, D, PX, PY, Along, Across) :-
    A is D * pi / 180,
    Dx is PX - X, Dy is PY - Y,
    Along is Dx * cos(A) + Dy * sin(A),
    Across is -Dx * sin(A) + Dy * cos(A).

%!  least_squares(+Rays, -TX, -TY) is semidet.
%
%   The point nearest to all the rays' lines: sum over rays of n n^T x =
%   sum of n n^T p, n a ray's normal, p its origin.
least_squares(Rays, TX, TY) :-
    foldl(normal_equations, Rays, 0.0-0.0-0.0-0.0-0.0, A-B-C-E-F),
    Det is A * C - B * B,
    abs(Det) > 1.0e-9,
    TX is (E * C - B * F) / Det,
    TY is (A * F - B * E) / Det.

%!  normal_equations(+Ray, +Sums0, -Sums) is det.
normal_equations(ray(_, X, Y, D), A0-B0-C0-E0-F0, A-B-C-E-F) :-
    R is D * pi / 180,
    Nx is -sin(R), Ny is cos(R),
    P is Nx * X + Ny * Y,
    A is A0 + Nx * Nx, B is B0 + Nx * Ny, C is C0 + Ny * Ny,
    E is E0 + Nx * P, F is F0 + Ny * P.


                 /*******************************
                 *            CHOOSING          *
                 *******************************/

%!  choose(+Looked, +N, +D, +X, +Y, -Choice) is det.
%
%   Choice is Heading-Why: the direction to go in and the rule that gave it.
choose(looked(true, _Seen), N, _D, X, Y, Heading-suspect) :-
    \+ believed_target(X, Y, at(_, _, _)),      % this sighting broke the fix...
    prior_fix(N, PX, PY),                       % ...that the earlier ones made
    !,
    bearing_to(at(PX, PY, []), X, Y, Heading).
choose(looked(true, Seen), _N, _D, _X, _Y, Seen-in_sight) :- !.
choose(not_looked(Bearing), _N, _D, _X, _Y, Bearing-behind) :- !.
choose(_, N, D, _X, _Y, Behind-look_behind) :-
    time_to_look_behind(N),
    !,
    retractall(turned_round(_)),
    assertz(turned_round(N)),
    angle_diff(D, 180, Behind).
choose(_, _N, _D, X, Y, Heading-Why) :-
    believed_target(X, Y, Belief),
    !,
    bearing_to(Belief, X, Y, Heading),
    (   Belief = at(_, _, _)
    ->  Why = triangulated
    ;   Why = last_seen_direction
    ).
choose(_, _N, _D, _X, _Y, Initial-initial_direction) :-
    initial_state(Initial, _, _).

%!  prior_fix(+N, -PX, -PY) is semidet.
%
%   The believed position that the sightings before turn N made (as
%   believed_target/3 makes it).  A sighting that disagrees with it is
%   suspect: the eye takes a red distractor for the target now and then,
%   and one such ray must not undo what several agreeing ones found.
prior_fix(N, PX, PY) :-
    findall(ray(M, X, Y, D), ( sighting(M, X, Y, D), M < N ), All),
    latest(All, Rays),
    fix_on_latest_ray(Rays, PX, PY, _).

%!  time_to_look_behind(+N) is semidet.
%
%   The target has been out of sight for lost_turns_to_look_behind turns
%   (or never seen that long in this goal), and the robot has not turned round for as
%   long: a look covers only the front +-97 degrees, and a target passed by
%   is behind.
time_to_look_behind(N) :-
    parameter(lost_turns_to_look_behind, Lost),
    (   last_seen(Last)
    ->  true
    ;   goal_started(Last)              % never seen in this goal: since it began
    ->  true
    ;   Last = 1
    ),
    N - Last >= Lost,
    (   turned_round(Round)
    ->  N - Round >= Lost
    ;   true
    ).

%!  bearing_to(+Belief, +X, +Y, -Bearing) is det.
%
%   The absolute direction (degrees) from (X, Y) toward what is believed.
bearing_to(at(TX, TY, _), X, Y, Bearing) :-
    Bearing is atan2(TY - Y, TX - X) * 180 / pi.
bearing_to(along(Dir), _X, _Y, Dir).

%!  out_of_view(+D, +Bearing) is semidet.
%
%   A look from heading D cannot see anything in direction Bearing.
out_of_view(D, Bearing) :-
    angle_diff(Bearing, D, Off),
    parameter(view_half_width_deg, Half),
    abs(Off) > Half.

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


                 /*******************************
                 *              LOG             *
                 *******************************/

%!  log_belief(+N, +X, +Y, +Heading, +Why) is det.
%
%   One line: what is believed of the target, and why Heading was chosen.
log_belief(N, X, Y, Heading, Why) :-
    (   believed_target(X, Y, at(TX, TY, Turns))
    ->  length(Turns, Count),
        format(string(Target), "target at (~2f, ~2f) from ~w sightings",
               [TX, TY, Count])
    ;   believed_target(X, Y, along(Dir))
    ->  format(string(Target), "target along ~1f (no fix yet)", [Dir])
    ;   Target = "target never seen"
    ),
    (   last_seen(Last)
    ->  Ago is N - Last,
        format(string(Seen), ", last seen ~w turns ago", [Ago])
    ;   Seen = ""
    ),
    reason(Why, Reason),
    format("belief: ~w~w; heading ~1f: ~w~n", [Target, Seen, Heading, Reason]).

%!  reason(+Why, -Text) is det.
reason(in_sight, "in sight, toward it").
reason(suspect, "in sight, but not where the earlier sightings agree it is: \c
                 a distractor? toward their fix").
reason(behind, "not looking: the believed target is behind, turn toward it first").
reason(triangulated, "lost sight, toward the triangulated target").
reason(last_seen_direction, "lost sight, in the direction it was last seen").
reason(initial_direction, "never seen, the initial direction").
reason(look_behind, "out of sight too long: turn round, the next look covers what is behind").


                 /*******************************
                 *           EMBEDDING          *
                 *******************************/

%!  run_top(+Host, +Port, -Error) is det.
%
%   top/2 for an embedding host (pyswip): Error is '' or the message.
run_top(Host, Port, Error) :-
    catch(( top(Host, Port), Error = '' ), E, qbo_error_message(E, Error)).

%!  run_mission(+Host, +Port, +Goals, -Error) is det.
%
%   mission/3 for an embedding host (pyswip): Error is '' or the message.
run_mission(Host, Port, Goals, Error) :-
    catch(( mission(Host, Port, Goals), Error = '' ), E, qbo_error_message(E, Error)).
