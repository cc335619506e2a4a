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

The log is decide.pl's (the Fig. 4 lines) plus one line a turn saying what
the program believes and why it chose its operator:

    belief: target at (2.03, 0.41) from 3 sightings, last seen 2 turns ago; \
    heading 11.4: lost sight, toward the triangulated target

Run it as decide.pl runs:

    $ swipl -g 'top(localhost,50001)' -t halt prolog/beliefs.pl
*/

:- module(beliefs,
          [ top/2,                  % +Host, +Port
            run_top/3               % +Host, +Port, -Error (for pyswip)
          ]).

:- use_module(qbo_wire).
:- use_module(library(lists)).
:- use_module(library(apply)).

:- dynamic
    turn/1,                 % turn(N): the number of this episode's current turn
    initial_state/3,        % initial_state(D, X, Y): the first sensor block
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

%!  initialize is det.
%
%   Reset every belief, so that top/2 can run again in one session.
initialize :-
    retractall(turn(_)),
    retractall(initial_state(_, _, _)),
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
%   The first block records the initial state and answers `none` (as the
%   paper's program does); every later one perceives, updates the
%   beliefs, and chooses.
decide(1, sensors(D, X, Y, _), _In, _Out, none) :-
    !,
    assertz(initial_state(D, X, Y)).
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
    choose(Looked, N, D, X, Y, Heading-Why),
    operator(Obj, Heading, Operator),
    log_belief(N, X, Y, Heading, Why).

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
%   (or never seen that long), and the robot has not turned round for as
%   long: a look covers only the front +-97 degrees, and a target passed by
%   is behind.
time_to_look_behind(N) :-
    parameter(lost_turns_to_look_behind, Lost),
    (   last_seen(Last)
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
