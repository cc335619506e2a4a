/** <module> What the sightings say: perceiving, believing, dropping a belief

The perception of beliefs.pl, on its belief state (belief_state.pl):
every sighting of the target is kept as a ray ray(N, X, Y, Dir) (on turn
N, seen from odometry (X, Y) along the absolute direction Dir); the
recent ones that agree make a fix (rays.pl); looks that should have seen
the fixed target and did not, or standing where it is believed to be,
refute it.  Every predicate takes the state and gives it back, noting
what it has to say (note/4).
*/

:- module(perception,
          [ perceive/8,             % +Found, +Seen, +D, +X, +Y, +Obj, +Beliefs0, -Beliefs
            drop_a_belief_the_path_contradicts/4, % +X, +Y, +Beliefs0, -Beliefs
            believed_target/2,      % +Beliefs, -Belief
            recent_sightings/2,     % +Beliefs, -Rays
            prior_fix/4             % +Beliefs, +N, -PX, -PY
          ]).

:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(yall)).
:- use_module(belief_state, [note/4]).
:- use_module(rays, [fix_on_latest_ray/4, bearing_to/4, angle_diff/3]).

%!  parameter(?Name, ?Value) is nondet.
%
%   The numbers of perceiving, with their units and why.
parameter(visited_m, 0.3).              % standing this near a fix refutes it (by 0.2 m)
parameter(recent_sightings, 4).         % odometry drifts (scrapes): only recent rays agree
parameter(contradict_range_m, 0.7).     % nearer than this a look may miss the target
parameter(contradict_within_deg, 60).   % a look surely covers this much of the heading
parameter(contradictions_to_drop, 3).   % failed looks in a row that drop a belief

%!  perceive(+Found, +Seen, +D, +X, +Y, +Obj, +Beliefs0, -Beliefs) is det.
%
%   Update the beliefs from a look.  A sighting is kept as a ray.  A
%   failed look where the believed target should have been in view counts
%   against that belief; enough of them in a row drop it.
perceive(true, Seen, _D, X, Y, _Obj, S0, S) :-
    !,
    track(_, _, Sm, _, _) = S0.track,
    (   S0.goal == none
    ->  Target = target
    ;   Target = S0.goal
    ),
    append(S0.sightings, [ray(S0.turn, X, Y, Seen)], Sightings),
    S1 = S0.put(_{rays: [ray_at(Target, Sm, Seen)|S0.rays], sightings: Sightings,
                  last_seen: S0.turn, contradicted: 0}),
    note("target found~n", [], S1, S).
perceive(false, _Seen, D, X, Y, Obj, S0, S) :-
    note("target not found~n", [], S0, S1),
    (   Obj == 0,
        believed_target(S1, at(TX, TY, Rays)),
        should_have_seen(D, X, Y, TX, TY)
    ->  K is S1.contradicted + 1,
        (   parameter(contradictions_to_drop, Drop),
            K >= Drop
        ->  drop_belief(Rays, S1, S2),
            S = S2.put(contradicted, 0)
        ;   S = S1.put(contradicted, K)
        )
    ;   S = S1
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

%!  drop_belief(+Turns, +Beliefs0, -Beliefs) is det.
%
%   Forget the sightings a contradicted position was made of (and older).
drop_belief(Turns, S0, S) :-
    parameter(contradictions_to_drop, Drop),
    note("belief dropped: ~w looks in a row missed the target where \c
          the sightings of turns ~w put it~n", [Drop, Turns], S0, S1),
    forget_sightings_until(Turns, S1, S).

%!  forget_sightings_until(+Turns, +Beliefs0, -Beliefs) is det.
%
%   Forget the sightings of a refuted belief, and every older one: older
%   rays have drifted more, and would only make the same belief again.
forget_sightings_until(Turns, S0, S) :-
    max_list(Turns, Last),
    exclude({Last}/[ray(N, _, _, _)]>>(N =< Last), S0.sightings, Kept),
    S = S0.put(sightings, Kept).

%!  drop_a_belief_the_path_contradicts(+X, +Y, +Beliefs0, -Beliefs) is det.
%
%   The robot stands where it believes the target is, and the episode goes
%   on: the target is not within reach (the server would have ended the
%   episode), so the belief is wrong by more than the reach less
%   visited_m; forget the sightings it was made of.
drop_a_belief_the_path_contradicts(X, Y, S0, S) :-
    (   believed_target(S0, at(TX, TY, Turns)),
        parameter(visited_m, Near),
        sqrt((TX - X)**2 + (TY - Y)**2) < Near
    ->  note("belief dropped: the robot stands ~2f m from where the sightings \c
              of turns ~w put the target, and has not reached it~n",
             [sqrt((TX - X)**2 + (TY - Y)**2), Turns], S0, S1),
        forget_sightings_until(Turns, S1, S2),
        S = S2.put(contradicted, 0)
    ;   S = S0
    ).


%!  believed_target(+Beliefs, -Belief) is semidet.
%
%   What the program believes of the target: at(TX, TY, Turns) when the
%   recent sightings of Turns (three or more, the latest among them) agree
%   on a position: the point on the latest ray at the range they agree on;
%   else along(Dir) for the direction of the latest sighting.  Fails when
%   the target was never seen (or every sighting was dropped).
believed_target(S, Belief) :-
    recent_sightings(S, Rays),
    Rays \== [],
    (   fix_on_latest_ray(Rays, TX, TY, Turns)
    ->  Belief = at(TX, TY, Turns)
    ;   last(Rays, ray(_, _, _, Dir)),
        Belief = along(Dir)
    ).

%!  recent_sightings(+Beliefs, -Rays) is det.
%
%   The latest sightings, oldest first, as ray(N, X, Y, Dir) terms.
recent_sightings(S, Rays) :-
    latest(S.sightings, Rays).

%!  latest(+All, -Recent) is det.
%
%   The last recent_sightings of All (oldest first).
latest(All, Recent) :-
    parameter(recent_sightings, Keep),
    length(All, Count),
    Skip is max(0, Count - Keep),
    length(Old, Skip),
    append(Old, Recent, All).

%!  prior_fix(+Beliefs, +N, -PX, -PY) is semidet.
%
%   The believed position that the sightings before turn N made (as
%   believed_target/2 makes it).  A sighting that disagrees with it is
%   suspect: the eye takes a red distractor for the target now and then,
%   and one such ray must not undo what several agreeing ones found.
prior_fix(S, N, PX, PY) :-
    include({N}/[ray(M, _, _, _)]>>(M < N), S.sightings, All),
    latest(All, Rays),
    fix_on_latest_ray(Rays, PX, PY, _).
