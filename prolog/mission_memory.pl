/** <module> What a mission's goals leave for the goals after them

beliefs.pl's memory across the goals of a mission: each target's
sightings filed under its name when its goal ends and taken up again
when the mission comes back to it, where each reached target's post
stands (an obstacle the sonars hardly see), and the odometry heading's
drift, fitted to where every other target's rays meet (drift.pl).
*/

:- module(mission_memory,
          [ begin_goal/3,           % +Goal, +Beliefs0, -Beliefs
            file_sightings/3,       % +Goal, +Beliefs0, -Beliefs
            posts_but/3,            % +Goal, +Posts, -Others
            drift/3,                % +Beliefs, -K, -Rays
            estimate_drift/2        % +Beliefs0, -Beliefs
          ]).

:- use_module(belief_state).
:- use_module(perception).
:- use_module(drift, [best_drift/5]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(yall)).

%!  parameter(?Name, ?Value) is nondet.
%
%   The numbers of the memory, with their units and why.
parameter(post_range_m, 0.65).          % a post from its last sighting: the reaching
                                        % step (0.3 m) then ended within 0.5 m of it


                 /*******************************
                 *             GOALS            *
                 *******************************/

%!  begin_goal(+Goal, +Beliefs0, -Beliefs) is det.
%
%   Forget what belonged to the goal before (its initial state, its
%   looks, the obstacles it met), take up the sightings filed under
%   Goal's name, if any.
begin_goal(Goal, S0, S) :-
    (   selectchk(Goal-filed(Sightings, LastSeen), S0.filed, Filed)
    ->  true
    ;   Filed = S0.filed, Sightings = [], LastSeen = none
    ),
    S = S0.put(_{goal: Goal, initial: none, sightings: Sightings, last_seen: LastSeen,
                 turned_round: none, contradicted: 0, echoes: [], filed: Filed}).

%!  file_sightings(+Goal, +Beliefs0, -Beliefs) is det.
%
%   Keep the goal's sightings under its name, for a later goal to it, and
%   where its post stands, for every later goal to keep clear of.
file_sightings(Goal, S0, S) :-
    append(S0.filed, [Goal-filed(S0.sightings, S0.last_seen)], Filed),
    posts_but(Goal, S0.posts, Others),
    (   post_estimate(S0, PX, PY)
    ->  append(Others, [post(Goal, PX, PY)], Posts)
    ;   Posts = Others
    ),
    S = S0.put(_{filed: Filed, posts: Posts}).

%!  post_estimate(+Beliefs, -PX, -PY) is semidet.
%
%   Where the current goal's target stands: its fix, else post_range_m
%   along its last sighting.  Fails when it was never seen (home).
post_estimate(S, PX, PY) :-
    believed_target(S, at(PX, PY, _)),
    !.
post_estimate(S, PX, PY) :-
    recent_sightings(S, Rays),
    last(Rays, ray(_, X, Y, D)),
    parameter(post_range_m, Range),
    PX is X + Range * cos(D * pi / 180),
    PY is Y + Range * sin(D * pi / 180).


                 /*******************************
                 *            DRIFT             *
                 *******************************/

%!  drift(+Beliefs, -K, -Rays) is det.
%
%   The odometry heading's drift in degrees a metre of travel, as
%   estimated (estimate_drift/2), else 0 from no rays.
drift(S, K, Rays) :-
    (   S.drift = drift(K, Rays)
    ->  true
    ;   K = 0.0, Rays = 0
    ).

%!  estimate_drift(+Beliefs0, -Beliefs) is det.
%
%   Fit the drift to every other target's sightings of the mission
%   (best_drift/5, drift.pl), then track the position again from the
%   start with it.
estimate_drift(S0, S) :-
    S0.path == [],
    !,
    S = S0.put(drift, drift(0.0, 0)).
estimate_drift(S0, S) :-
    reverse(S0.path, Path),
    reverse(S0.rays, Rays0),
    Goal = S0.goal,
    findall(T, ( member(ray_at(T, _, _), Rays0), T \== Goal ), Ts0),
    sort(Ts0, Targets),
    findall(T-Seen, ( member(T, Targets),
                      findall(Sm-D, member(ray_at(T, Sm, D), Rays0), Seen) ),
            Sightings),
    best_drift(Path, Sightings, Best, Rays, Corrected),
    (   Rays > 0
    ->  Drift = drift(Best, Rays)
    ;   Drift = drift(0.0, 0)
    ),
    Drift = drift(K, _),
    track(X, Y, Sm, _, _) = S0.track,
    last(Corrected, _-CX-CY),               % the latest block's, corrected by Best
    S1 = S0.put(_{drift: Drift, track: track(X, Y, Sm, CX, CY)}),
    note("belief: odometry drift ~2f deg/m, fitted to ~w sightings of the \c
          targets ~w~n", [K, Rays, Targets], S1, S).

%!  posts_but(+Goal, +Posts, -Others) is det.
%
%   The posts of the targets other than Goal's.
posts_but(Goal, Posts, Others) :-
    exclude({Goal}/[post(Name, _, _)]>>(Name == Goal), Posts, Others).
