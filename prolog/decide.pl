/** <module> The action decision making program of the paper, Sec. 4.2

This is the paper's program made runnable in SWI-Prolog 9, with its
structure and its names kept: top/2 -> client/2 -> searching/2 ->
search_target/7 -> (get_directions/2, around_search/4 (whose
recognize_target/3 is qbo_look/4 here), decide_action/6 -> go_forward/4).
The paper's pseudo calls read_line_to_codes/5 and name/8 became
qbo_read_logged_block/2 (which also prints the block, as Fig. 4 shows) and
qbo_look/4 of qbo_wire.pl, the client side of the wire format
(docs/reference/protocol.md) that every decision program here shares; the
connection's socket, which the paper passes along, is no argument here.

Run it by hand against a server (`make serve`):

    $ swipl prolog/decide.pl
    ?- top(localhost, 50001).

or in one go, exiting 0 when the server ends the episode:

    $ swipl -g 'top(localhost,50001)' -t halt prolog/decide.pl

Only top/2 is exported; the tests (decide.plt) reach the
paper's other predicates as `decide:Name(...)`.
*/

:- module(decide,
          [ top/2                   % +Host, +Port
          ]).

:- use_module(qbo_wire).

:- dynamic first/0, initial_state/3.


                 /*******************************
                 *            TOP LEVEL         *
                 *******************************/

%!  top(+Host, +Port) is det.
%
%   The paper's Toplevel (`Toplevel :- Initialize, Goal.`): forget any
%   earlier episode, then play the robot's goal against the atomic-action
%   server at Host:Port.  Succeeds when the server ends the episode by
%   closing the connection; throws an error(qbo_..., _) when the connection
%   cannot be made or the server sends something that is not the protocol.
top(Host, Port) :-
    initialize,
    client(Host, Port).

%!  initialize is det.
%
%   Reset the state of an earlier episode so that top/2 can run again in
%   the same Prolog session: first/0 marks "no sensor block seen yet";
%   initial_state/3 is asserted from the first block by search_target/7.
initialize :-
    retractall(first),
    retractall(initial_state(_, _, _)),
    assertz(first).

%!  client(+Host, +Port) is det.
%
%   The paper's TCP client: connect to the server managing Q.bo's atomic
%   actions and call the robot's goal.  The streams are closed however
%   the goal ends (qbo_episode/3).
client(H, P) :-
    qbo_episode(H, P, searching).

%!  searching(+I, +O) is det.
%
%   The robot's goal, "search the target" (`Goal :- Percept, Goal'.`):
%   read the sensor block, log it, let search_target/7 choose the atomic
%   action, send it and recurse.  The goal is reached when the server
%   closes the connection where the next sensor block would be.
searching(I, O) :-
    qbo_read_logged_block(I, Block),
    (   Block == end_of_file
    ->  true
    ;   Block = sensors(D, X, Y, Obj),
        search_target(D, X, Y, Operator, Obj, I, O),
        qbo_send(O, Operator),
        searching(I, O)
    ).


                 /*******************************
                 *   ACTION DECISION MAKING     *
                 *******************************/

%!  search_target(+D, +X, +Y, -Op, +Obj, +Input, +Output) is det.
%
%   Action decision making routine.  The first clause is selected only
%   the first time, when the initial state is obtained, and returns the
%   no-operation action `none`.  Otherwise look around for the target
%   and decide the action from what was seen and from Obj, the obstacle
%   flag of the sensor block (1 = an obstacle in front).
search_target(D, X, Y, Op, _Obj, _Input, _Output) :-
    retract(first),
    !,                      % never retry the main rule for this block
    assertz(initial_state(D, X, Y)),
    Op = none.
search_target(D, _X, _Y, Op, Obj, Input, Output) :-
    get_directions(D, I),
    around_search(F, FD, Input, Output),
    decide_action(F, FD, D, I, Op, Obj).

%!  get_directions(+Direction, -Initial_Direction) is det.
%
%   The direction Q.bo faced in the initial state.
get_directions(_Direction, Initial_Direction) :-
    initial_state(Initial_Direction, _, _).

%!  around_search(-Found, -Found_Direction, +Input, +Output) is det.
%
%   Send `looking_Qbo` to Q.bo (look around for the target while moving
%   the head) and read what it saw: recognize_target.  Q.bo answers
%   `true` and the target's absolute direction (degrees) when it
%   recognised the target, `false` and `0.0` otherwise.
around_search(Found, Found_Direction, Input, Output) :-
    qbo_look(Input, Output, Found, Found_Direction).

%!  decide_action(+F, +FD, +D, +I, -Op, +Obj) is det.
%
%   If Q.bo recognised the target (F = true) it goes toward the target's
%   direction FD; otherwise toward the initial direction I.
decide_action(F, FD, D, _I, Op, Obj) :-
    F = true,
    !,
    write('target found'), nl,
    go_forward(D, FD, Op, Obj).
decide_action(_F, _FD, D, I, Op, Obj) :-
    !,
    write('target not found'), nl,
    go_forward(D, I, Op, Obj).

%!  go_forward(+Direction, +Initial_Direction, -Operator, +Obj) is det.
%
%   With an obstacle in front (Obj = 1) go forward avoiding it,
%   `search_Qbo/1`; otherwise go forward a fixed distance until an
%   obstacle is found, `forward_Qbo/1`.  The second argument is the
%   direction to go in (the paper names it after its usual value).
go_forward(_Direction, Initial_Direction, Operator, Obj) :-
    Obj = 1,
    !,
    Operator = search_Qbo(Initial_Direction).
go_forward(_Direction, Initial_Direction, Operator, _Obj) :-
    !,
    Operator = forward_Qbo(Initial_Direction).
