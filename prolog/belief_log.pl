/** <module> The line beliefs.pl prints each turn: what it believes, and why

One line a turn, beside the Fig. 4 log ("belief: target at (2.03, 0.41)
from 3 sightings, ...; heading 11.4: lost sight, ..."): what is believed
of the target (perception.pl's believed_target/2), how long ago it was
seen, the heading chosen and the rule that chose it, noted in the belief
state (belief_state.pl's note/4) for the loop to print.
*/

:- module(belief_log,
          [ log_belief/5            % +N, +Heading, +Why, +Beliefs0, -Beliefs
          ]).

:- use_module(belief_state, [note/4]).
:- use_module(perception, [believed_target/2]).

%!  log_belief(+N, +Heading, +Why, +Beliefs0, -Beliefs) is det.
%
%   Note one line: what is believed of the target, and why Heading was
%   chosen on turn N.
log_belief(N, Heading, Why, S0, S) :-
    (   believed_target(S0, at(TX, TY, Turns))
    ->  length(Turns, Count),
        format(string(Target), "target at (~2f, ~2f) from ~w sightings",
               [TX, TY, Count])
    ;   believed_target(S0, along(Dir))
    ->  format(string(Target), "target along ~1f (no fix yet)", [Dir])
    ;   Target = "target never seen"
    ),
    (   S0.last_seen \== none
    ->  Ago is N - S0.last_seen,
        format(string(Seen), ", last seen ~w turns ago", [Ago])
    ;   Seen = ""
    ),
    reason(Why, Reason),
    note("belief: ~w~w; heading ~1f: ~w~n", [Target, Seen, Heading, Reason], S0, S).

%!  reason(+Why, -Text) is det.
reason(in_sight, "in sight, toward it").
reason(suspect, "in sight, but not where the earlier sightings agree it is: \c
                 a distractor? toward their fix").
reason(behind, "not looking: the believed target is behind, turn toward it first").
reason(triangulated, "lost sight, toward the triangulated target").
reason(last_seen_direction, "lost sight, in the direction it was last seen").
reason(initial_direction, "never seen, the initial direction").
reason(look_behind, "out of sight too long: turn round, the next look covers what is behind").
