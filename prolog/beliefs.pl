/** <module> A decision program with beliefs from past perceptions

The paper's future work, "utilizing beliefs gained by past perceptions",
on the paper's own terms: the same protocol v1 (docs/reference/protocol.md),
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
    row failed where the believed target should have been in view;
  - the obstacles the sonars found in this goal, as points where each
    block with an obstacle in front had it (obstacles.pl).

The rules, in the order they are tried (choose/7):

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
Then a heading (but a look-behind's) that runs into obstacles met before
is turned onto a way round them, a search_Qbo (go_round_echoes/8).

A believed target more than 95 degrees off the heading cannot come into
view (looking_Qbo moves the head +-66 degrees, the camera sees +-31): the
program does not look then, it turns first.  Two kinds of evidence drop a
believed position: three looks in a row that should have seen it and did
not, and standing on it (the episode would have ended at the target).

Missions (the protocol's Missions; the paper's "multiple goals"):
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
  - how fast its odometry heading drifts as it drives (degrees a metre),
    fitted when home is the goal to where each target's rays meet
    (drift.pl), so that its track can be turned back by the drift so far.
A goal `home` has nothing to look at (looking_Qbo answers false there):
the program does not look, and heads for home along that corrected
track, round obstacles as the paper goes round them, and searches round
the place it believes home is when it gets there (ways.pl).

The program is a loop (turns/4, the only part that speaks to the server
or prints) over pure predicates on a belief state (a `beliefs` dict,
initial_beliefs/1): each turn begins (begin_turn/3), perceives and
decides whether to look (before_look/4), then chooses (after_look/5);
what they have to say is kept in the state's `notes` until the loop
prints it: the Fig. 4 lines and belief_log.pl's line a turn.

Run it as decide.pl runs, or on a mission:

    $ swipl -g 'top(localhost,50001)' -t halt prolog/beliefs.pl
    $ swipl -g 'mission(localhost,50001,[red,blue,home])' -t halt prolog/beliefs.pl
*/

:- module(beliefs,
          [ top/2,                  % +Host, +Port
            mission/3,              % +Host, +Port, +Goals
            decide/5                % +Block, +Answer, +Beliefs0, -Beliefs, -Operator
          ]).

:- use_module(qbo_wire).
:- use_module(belief_state).
:- use_module(perception).
:- use_module(rays).
:- use_module(mission_memory).
:- use_module(ways).
:- use_module(obstacles).
:- use_module(belief_log).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(yall)).

%!  parameter(?Name, ?Value) is nondet.
%
%   The numbers of the rules, with their units and why.
parameter(view_half_width_deg, 95).     % head +-66 + camera +-31 (docs/reference/qbo-facts.md), less 2
parameter(lost_turns_to_look_behind, 5).    % about 1.5 m without the target in view


                 /*******************************
                 *           THE LOOP           *
                 *******************************/

%!  top(+Host, +Port) is det.
%
%   Play the goal against the atomic-action server at Host:Port, as
%   decide.pl's top/2 does, from no beliefs.
top(Host, Port) :-
    initial_beliefs(S0),
    qbo_episode(Host, Port, turns(S0, _)).

%!  mission(+Host, +Port, +Goals) is det.
%
%   Play the goals of a mission in order, one connection each (docs/reference/protocol.md,
%   Missions), keeping home and the targets' sightings across them.  Goals
%   is a list of target names and `home`.  A goal the server ended
%   unreached ends the mission: the next goal's connection is refused, and
%   that is the error raised.
mission(Host, Port, Goals) :-
    must_be(list(atom), Goals),
    initial_beliefs(S0),
    foldl(play_goal(Host, Port), Goals, S0, _).

%!  play_goal(+Host, +Port, +Goal, +Beliefs0, -Beliefs) is det.
play_goal(Host, Port, Goal, S0, S) :-
    begin_goal(Goal, S0, S1),
    format("goal: ~w~n", [Goal]),
    qbo_episode(Host, Port, turns(S1, S2)),
    file_sightings(Goal, S2, S).

%!  turns(+Beliefs0, -Beliefs, +In, +Out) is det.
%
%   One turn per sensor block until the server ends the episode: read the
%   block, begin the turn, look if the beliefs want a look, choose, print
%   what was noted, send the operator.  The only predicate that speaks to
%   the server or prints.  The server may end the episode in the middle of
%   a look (qbo_end_of_episode): Beliefs are then the turn's so far.
turns(S0, S, In, Out) :-
    qbo_read_logged_block(In, Block),
    (   Block == end_of_file
    ->  S = S0
    ;   begin_turn(Block, S0, S1),
        before_look(Block, S1, S2, Next),
        (   Next == look
        ->  catch(( qbo_look(In, Out, Found, Seen), Looked = looked(Found, Seen) ),
                  qbo_end_of_episode, Looked = ended)
        ;   Looked = Next
        ),
        (   Looked == ended
        ->  print_notes(S2, S)
        ;   end_turn(Block, Looked, S2, S3, Operator),
            print_notes(S3, S4),
            qbo_send(Out, Operator),
            turns(S4, S, In, Out)
        )
    ).

%!  print_notes(+Beliefs0, -Beliefs) is det.
print_notes(S0, S) :-
    notes(S0, S, Lines),
    forall(member(Format-Args, Lines), format(Format, Args)).

%!  decide(+Block, +Answer, +Beliefs0, -Beliefs, -Operator) is det.
%
%   One whole turn without the loop, for tests and other hosts: Answer is
%   looked(Found, Dir), the look's answer if the turn looks (and not_asked
%   if it must not).  Beliefs keep the turn's notes.
decide(Block, Answer, S0, S, Operator) :-
    begin_turn(Block, S0, S1),
    before_look(Block, S1, S2, Next),
    (   Next \== look
    ->  Looked = Next
    ;   Answer = looked(_, _)
    ->  Looked = Answer
    ;   domain_error(look_answer, Answer)
    ),
    end_turn(Block, Looked, S2, S, Operator).


                 /*******************************
                 *            A TURN            *
                 *******************************/

%!  begin_turn(+Block, +Beliefs0, -Beliefs) is det.
%
%   The next turn, the obstacle the block found in front remembered, and
%   the track extended by the block's odometry step, turned back by the
%   drift accumulated over the path so far (the odometry and the truth
%   agree where the mission starts).
begin_turn(sensors(D, X, Y, Obj), S0, S) :-
    N is S0.turn + 1,
    (   Obj == 1
    ->  echo_points(D, X, Y, Found),
        Echoes = [N-Found|S0.echoes]
    ;   Echoes = S0.echoes
    ),
    track(X0, Y0, S0m, CX0, CY0) = S0.track,
    drift(S0, K, _),
    DX is X - X0, DY is Y - Y0,
    Step is sqrt(DX**2 + DY**2),
    Sm is S0m + Step,
    Back is -K * Sm * pi / 180,
    CX is CX0 + DX * cos(Back) - DY * sin(Back),
    CY is CY0 + DX * sin(Back) + DY * cos(Back),
    S = S0.put(_{turn: N, track: track(X, Y, Sm, CX, CY), path: [Sm-X-Y|S0.path],
                 echoes: Echoes}).

%!  before_look(+Block, +Beliefs0, -Beliefs, -Next) is det.
%
%   What the turn does before it may look.  A goal's first block records
%   its initial state (and the mission's first block, home) and answers
%   `none` (as the paper's program does): Next = answer(none).  Toward
%   home there is nothing to look at: the odometry leads (answer(Op)).
%   Else a belief the path refutes is dropped, and Next is look, or
%   not_looked(Bearing) when the believed target is out of any look's view.
before_look(sensors(D, X, Y, _), S0, S, answer(none)) :-
    S0.initial == none,
    !,
    (   S0.home == none
    ->  Home = home(X, Y)
    ;   Home = S0.home
    ),
    S = S0.put(_{initial: initial(D, X, Y), goal_started: S0.turn, home: Home}).
before_look(sensors(_D, X, Y, Obj), S0, S, answer(Operator)) :-
    S0.goal == home,
    !,
    (   S0.drift == none
    ->  estimate_drift(S0, S1)
    ;   S1 = S0
    ),
    home(HX, HY) = S1.home,
    track(_, _, Sm, CX, CY) = S1.track,
    drift(S1, K, Samples),
    home_aim(HX, HY, CX, CY, S1.waypoint, AX, AY, Waypoint),
    S2 = S1.put(waypoint, Waypoint),
    % the way in the corrected frame, turned into the odometry's heading
    Toward is atan2(AY - CY, AX - CX) * 180 / pi + K * Sm,
    steer_clear_of_posts(X, Y, Toward, Heading, S2, S3),
    operator(Obj, Heading, Operator),
    Distance is sqrt((HX - CX)**2 + (HY - CY)**2),
    home_aim_text(Waypoint, What),
    note("belief: home ~2f m away, at (~2f, ~2f) from (~2f, ~2f) by odometry \c
          corrected for a drift of ~2f deg/m (~w sightings); heading ~1f: ~w~n",
         [Distance, HX, HY, CX, CY, K, Samples, Heading, What], S3, S).
before_look(sensors(D, X, Y, _), S0, S, Next) :-
    drop_a_belief_the_path_contradicts(X, Y, S0, S),
    (   believed_target(S, Belief),
        Belief = at(_, _, _),
        bearing_to(Belief, X, Y, Bearing),
        out_of_view(D, Bearing)
    ->  Next = not_looked(Bearing)
    ;   Next = look
    ).

%!  after_look(+Block, +Looked, +Beliefs0, -Beliefs, -Operator) is det.
%
%   Perceive what the look saw (Looked = looked(Found, Dir)), or nothing
%   (not_looked(Bearing)), then choose (choose/7), say why, and go round
%   the obstacles met before (go_round_echoes/8): a search_Qbo then.
after_look(sensors(D, X, Y, Obj), Looked, S0, S, Operator) :-
    N = S0.turn,
    (   Looked = looked(Found, Seen)
    ->  perceive(Found, Seen, D, X, Y, Obj, S0, S1)
    ;   S1 = S0
    ),
    choose(Looked, N, D, X, Y, S1, Chosen-Why),
    (   Why == look_behind
    ->  S2 = S1.put(turned_round, N)
    ;   S2 = S1
    ),
    log_belief(N, Chosen, Why, S2, S3),
    go_round_echoes(X, Y, Chosen, Why, Way, How, S3, S4),
    steer_clear_of_posts(X, Y, Way, Heading, S4, S),
    (   How == planned
    ->  Operator = search_Qbo(Heading)
    ;   operator(Obj, Heading, Operator)
    ).

%!  go_round_echoes(+X, +Y, +Chosen, +Why, -Heading, -How, +Beliefs0, -Beliefs) is det.
%
%   way_round/7 (obstacles.pl) from (X, Y) past the obstacles met on the
%   goal's earlier turns (search_Qbo's scan sees the one in front whole),
%   toward the fix when the choice was the fix's, else along Chosen.  How
%   is `planned` (noted) when they are in the way: a search_Qbo then, as
%   a forward_Qbo's sonars miss a remembered box's corners.  A look-behind
%   goes back the way the robot came, which it knows is free.
go_round_echoes(_X, _Y, Chosen, look_behind, Chosen, clear, S, S) :- !.
go_round_echoes(X, Y, Chosen, Why, Heading, How, S0, S) :-
    (   memberchk(Why, [triangulated, behind]),
        believed_target(S0, at(TX, TY, _))
    ->  Goal = point(TX, TY)
    ;   Goal = none
    ),
    N = S0.turn,
    findall(P, ( member(M-Found, S0.echoes), M < N, member(P, Found) ), Points),
    way_round(X, Y, Chosen, Goal, Points, Heading, How),
    (   How == planned
    ->  length(Points, Count),
        note("belief: obstacles met before are in the way (~w points): \c
              heading ~1f -> ~1f, round them~n", [Count, Chosen, Heading], S0, S)
    ;   S = S0
    ).

%!  end_turn(+Block, +Looked, +Beliefs0, -Beliefs, -Operator) is det.
%
%   The turn's operator: before_look/4's answer(Operator), else what
%   after_look/5 chooses from Looked.
end_turn(_Block, answer(Operator), S, S, Operator) :- !.
end_turn(Block, Looked, S0, S, Operator) :-
    after_look(Block, Looked, S0, S, Operator).

%!  operator(+Obj, +Heading, -Operator) is det.
%
%   As the paper's go_forward/4: around an obstacle in front, ahead
%   otherwise.
operator(1, Heading, search_Qbo(Heading)) :- !.
operator(_, Heading, forward_Qbo(Heading)).

%!  steer_clear_of_posts(+X, +Y, +Heading0, -Heading, +Beliefs0, -Beliefs) is det.
%
%   steer_clear/6 (ways.pl) past the posts of the mission's other goals,
%   noting so when a post is in the way.
steer_clear_of_posts(X, Y, Heading0, Heading, S0, S) :-
    posts_but(S0.goal, S0.posts, Posts),
    steer_clear(X, Y, Posts, Heading0, Heading, Passing),
    (   Passing = post(Name, PX, PY)
    ->  note("belief: the ~w post at (~2f, ~2f) is in the way: heading ~1f -> ~1f~n",
             [Name, PX, PY, Heading0, Heading], S0, S)
    ;   S = S0
    ).

%!  home_aim_text(+Waypoint, -What) is det.
%
%   What the log says of home_aim/8's aim.
home_aim_text(none, "toward home") :- !.
home_aim_text(I, What) :-
    format(string(What), "not home yet: searching round it, point ~w", [I]).


                 /*******************************
                 *            CHOOSING          *
                 *******************************/

%!  choose(+Looked, +N, +D, +X, +Y, +Beliefs, -Choice) is det.
%
%   Choice is Heading-Why: the direction to go in on turn N, heading D at
%   (X, Y), and the rule that gave it.  It changes nothing: after_look/5
%   records a look-behind's turn.
choose(looked(true, _Seen), N, _D, X, Y, S, Heading-suspect) :-
    \+ believed_target(S, at(_, _, _)),         % this sighting broke the fix...
    prior_fix(S, N, PX, PY),                    % ...that the earlier ones made
    !,
    bearing_to(at(PX, PY, []), X, Y, Heading).
choose(looked(true, Seen), _N, _D, _X, _Y, _S, Seen-in_sight) :- !.
choose(not_looked(Bearing), _N, _D, _X, _Y, _S, Bearing-behind) :- !.
choose(_, N, D, _X, _Y, S, Behind-look_behind) :-
    time_to_look_behind(S, N),
    !,
    angle_diff(D, 180, Behind).
choose(_, _N, _D, X, Y, S, Heading-Why) :-
    believed_target(S, Belief),
    !,
    bearing_to(Belief, X, Y, Heading),
    (   Belief = at(_, _, _)
    ->  Why = triangulated
    ;   Why = last_seen_direction
    ).
choose(_, _N, _D, _X, _Y, S, Initial-initial_direction) :-
    initial(Initial, _, _) = S.initial.

%!  time_to_look_behind(+Beliefs, +N) is semidet.
%
%   The target has been out of sight for lost_turns_to_look_behind turns
%   (or never seen that long in this goal), and the robot has not turned
%   round for as long: a look covers only the front +-97 degrees, and a
%   target passed by is behind.
time_to_look_behind(S, N) :-
    parameter(lost_turns_to_look_behind, Lost),
    (   S.last_seen \== none
    ->  Last = S.last_seen
    ;   S.goal_started \== none         % never seen in this goal: since it began
    ->  Last = S.goal_started
    ;   Last = 1
    ),
    N - Last >= Lost,
    (   S.turned_round \== none
    ->  N - S.turned_round >= Lost
    ;   true
    ).

%!  out_of_view(+D, +Bearing) is semidet.
%
%   A look from heading D cannot see anything in direction Bearing.
out_of_view(D, Bearing) :-
    angle_diff(Bearing, D, Off),
    parameter(view_half_width_deg, Half),
    abs(Off) > Half.
