/** <module> The belief state of beliefs.pl: one term, threaded through a turn

beliefs.pl keeps what it knows between turns, and across a mission's
goals, in one `beliefs` dict (initial_beliefs/1 names its keys) that its
predicates take and give back: nothing is asserted, and a predicate's
result depends on its arguments only.  What the program has to say is
kept in the state too (note/4), until the loop prints it (notes/3).
*/

:- module(belief_state,
          [ initial_beliefs/1,      % -Beliefs
            note/4,                 % +Format, +Args, +Beliefs0, -Beliefs
            notes/3                 % +Beliefs0, -Beliefs, -Lines
          ]).

:- use_module(library(lists)).

%!  initial_beliefs(-Beliefs) is det.
%
%   What the program knows before a mission's (or a goal's) first block:
%   nothing.  The keys of the `beliefs` dict:
%
%     - turn: the current turn, counted across a mission;
%     - goal: the goal being played (none for top/2);
%     - initial: initial(D, X, Y), this goal's first sensor block, or none;
%     - goal_started: the turn of this goal's first block, or none;
%     - home: home(X, Y), the mission's first block's position, or none;
%     - filed: Goal-filed(Sightings, LastSeen), a past goal's, per goal;
%     - posts: post(Target, X, Y), where each reached target stands;
%     - track: track(X, Y, S, CX, CY), the last block's odometry, the path
%       length S so far and the position corrected for drift;
%     - path: S-X-Y of every block, the latest first;
%     - rays: ray_at(Target, S, Dir), every sighting at path length S, the
%       latest first;
%     - drift: drift(K, Rays), deg/m fitted to that many rays, or none;
%     - waypoint: the point of the search round home aimed at, or none;
%     - sightings: ray(N, X, Y, Dir), this goal's, oldest first: turn N,
%       seen from (X, Y) along Dir;
%     - last_seen: the turn of the latest sighting, or none;
%     - contradicted: looks in a row that missed the belief;
%     - turned_round: the turn of the latest look-behind, or none;
%     - echoes: N-Points, the obstacle the sonars found in front on turn
%       N of this goal (obstacles.pl's echo_points/4), the latest first;
%     - notes: what the program has to say, the latest first (notes/3).
initial_beliefs(beliefs{turn: 0, goal: none, initial: none, goal_started: none,
                        home: none, filed: [], posts: [],
                        track: track(0.0, 0.0, 0.0, 0.0, 0.0), path: [], rays: [],
                        drift: none, waypoint: none, sightings: [], last_seen: none,
                        contradicted: 0, turned_round: none, echoes: [], notes: []}).

%!  note(+Format, +Args, +Beliefs0, -Beliefs) is det.
%
%   Keep a line to print (format/2's Format and Args) for the loop.
note(Format, Args, S0, S) :-
    S = S0.put(notes, [Format-Args|S0.notes]).

%!  notes(+Beliefs0, -Beliefs, -Lines) is det.
%
%   The lines noted so far, oldest first, taken out of the state.
notes(S0, S, Lines) :-
    reverse(S0.notes, Lines),
    S = S0.put(notes, []).
