/** <module> The smallest decision program worth running: head where the target was last seen

The paper's program goes toward its *initial* direction whenever the
target is out of sight; this one goes toward the direction it last saw
the target in.  It is also the example of README "Write your own
decision program": a program is top(+Host, +Port) and its decisions,
the protocol is qbo_wire.pl's.

    $ swipl -g 'top(localhost,50001)' -t halt prolog/examples/last_seen.pl
*/

:- module(last_seen, [top/2]).
:- use_module('../qbo_wire').
:- dynamic heading/1.           % heading(D): where to go when the target is not in sight

%!  top(+Host, +Port) is det.
top(Host, Port) :-
    retractall(heading(_)),
    qbo_episode(Host, Port, turns).

%!  turns(+In, +Out) is det.
%
%   The first block sets the heading to the initial direction; then each
%   turn looks, and a sighting sets the heading to where the target is.
turns(In, Out) :-
    qbo_read_block(In, Block),
    (   Block == end_of_file
    ->  true
    ;   Block = sensors(D, _X, _Y, Obstacle),
        (   heading(_)
        ->  qbo_look(In, Out, Found, Seen),
            (   Found == true
            ->  retractall(heading(_)), assertz(heading(Seen))
            ;   true
            ),
            heading(Heading),
            operator(Obstacle, Heading, Operator)
        ;   assertz(heading(D)),
            Operator = none
        ),
        qbo_send(Out, Operator),
        turns(In, Out)
    ).

%!  operator(+Obstacle, +Heading, -Operator) is det.
operator(1, Heading, search_Qbo(Heading)).
operator(0, Heading, forward_Qbo(Heading)).
