/** <module> The action decision making program of the paper, Sec. 4.2

This is the paper's program made runnable in SWI-Prolog 9, with its
structure and its names kept: top/2 -> client/2 -> searching/3 ->
search_target/7 -> (get_directions/2, around_search/4 ->
recognize_target/3, decide_action/6 -> go_forward/4).  The paper's
pseudo calls read_line_to_codes/5 and name/8 became read_sensor_block/2
and look_answer/4.  The wire format is ../shared/PROTOCOL.md.

Run it by hand against a server (`make serve`):

    $ swipl prolog/decide.pl
    ?- top(localhost, 50001).

or in one go, exiting 0 when the server ends the episode:

    $ swipl -g 'top(localhost,50001)' -t halt prolog/decide.pl

Only top/2 and run_top/3 are exported; the tests (decide.plt) reach the
paper's other predicates as `decide:Name(...)`.
*/

:- module(decide,
          [ top/2,                  % +Host, +Port
            run_top/3               % +Host, +Port, -Error (for pyswip)
          ]).

:- use_module(library(socket)).
:- use_module(library(readutil)).

:- dynamic first/0, initial_state/3.

%!  connect_attempts(-Count, -PauseSeconds) is det.
%
%   How hard client/2 tries a refused connection, or a server busy with
%   another client: 10 tries 0.5 s apart, about 5 s in all, so that a
%   client started just before its server (or just as the previous
%   client leaves) still finds it.
connect_attempts(10, 0.5).


                 /*******************************
                 *            TOP LEVEL         *
                 *******************************/

%!  top(+Host, +Port) is det.
%
%   The paper's Toplevel (`Toplevel :- Initialize, Goal.`): forget any
%   earlier episode, then play the robot's goal against the atomic-action
%   server at Host:Port.  Succeeds when the server ends the episode by
%   closing the connection; throws qbo_error(Message) when the connection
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
%   the goal ends.
client(H, P) :-
    connect(H, P, S, I, O),
    prompt(_, ''),
    setup_call_cleanup(
        true,
        catch(searching(S, I, O), qbo_end_of_episode, true),
        close_streams(I, O)).

%!  searching(+S, +I, +O) is det.
%
%   The robot's goal, "search the target" (`Goal :- Percept, Goal'.`):
%   read the sensor block, log it, let search_target/7 choose the atomic
%   action, send it and recurse.  The goal is reached when the server
%   closes the connection where the next sensor block would be.
searching(S, I, O) :-
    read_sensor_block(I, Block),
    (   Block == end_of_file
    ->  true
    ;   Block = sensors(D, X, Y, Obj),
        log_sensors(D, X, Y, Obj),
        search_target(D, X, Y, Operator, Obj, I, O),
        write(Operator), nl, flush_output,
        write(O, Operator), nl(O),
        flush_output(O),
        searching(S, I, O)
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
%   the head) and read what it saw.
around_search(Found, Found_Direction, Input, Output) :-
    write(Output, looking_Qbo), nl(Output), flush_output(Output),
    recognize_target(Found, Found_Direction, Input).

%!  recognize_target(-Found, -Found_Direction, +Input) is det.
%
%   Q.bo answers `true` and the target's absolute direction (degrees)
%   when it recognised the target, `false` and `0.0` otherwise.
recognize_target(Found, Found_Direction, Input) :-
    read_protocol_line(Input, T1),
    read_protocol_line(Input, T2),
    look_answer(T1, T2, Found, Found_Direction).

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


                 /*******************************
                 *        WIRE PROTOCOL         *
                 *******************************/

%!  connect(+Host, +Port, -Socket, -In, -Out) is det.
%
%   tcp_connect/4 as in the paper, retried per connect_attempts/2 while
%   the server refuses or answers `busy` (PROTOCOL.md: it serves one
%   client at a time); then qbo_error/1.
connect(Host, Port, S, I, O) :-
    connect_attempts(Tries, Pause),
    connect(Host, Port, Tries, Pause, S, I, O).

%!  connect(+Host, +Port, +Tries, +Pause, -Socket, -In, -Out) is det.
connect(Host, Port, Tries, Pause, S, I, O) :-
    tcp_socket(S0),
    catch(tcp_connect(S0, Host:Port, I0, O0), error(Error, _), true),
    (   var(Error)
    ->  (   busy(I0)
        ->  close_streams(I0, O0),
            Why = "the action server is busy with another client"
        ;   S = S0, I = I0, O = O0
        )
    ;   tcp_close_socket(S0),
        error_text(Error, Why)
    ),
    (   nonvar(I)
    ->  true
    ;   Tries > 1
    ->  sleep(Pause),
        Left is Tries - 1,
        connect(Host, Port, Left, Pause, S, I, O)
    ;   connect_attempts(All, _),
        format(string(Msg),
               "cannot connect to the action server at ~w:~w: ~w \c
                (~w tries, ~w s apart)", [Host, Port, Why, All, Pause]),
        throw(qbo_error(Msg))
    ).

%!  busy(+In) is semidet.
%
%   The server's first line is `busy`: it is serving another client and
%   has closed this connection.  Peeks only, so a sensor block is left
%   for read_sensor_block/2 (its first block is longer than 5 characters).
busy(In) :-
    catch(peek_string(In, 5, Start), error(_, _), fail),
    (   Start == "busy\n"
    ;   Start == "busy"                    % without its newline: the end of stream
    ;   Start == "busy\r"
    ),
    !.

%!  error_text(+Error, -Text) is det.
error_text(socket_error(_, Text), Text) :- !.
error_text(Error, Text) :- term_string(Error, Text).

%!  close_streams(+In, +Out) is det.
%
%   Close both halves of the connection even when the peer is gone.
close_streams(I, O) :-
    close(O, [force(true)]),
    close(I, [force(true)]).

%!  read_protocol_line(+In, -Line) is det.
%
%   Read one line as a string, without its `\n` and without a `\r` before it
%   (PROTOCOL.md: a reader also accepts CR-LF).  Line is end_of_file at
%   the end of the stream.
read_protocol_line(In, Line) :-
    read_line_to_string(In, Text),
    (   Text == end_of_file
    ->  Line = end_of_file
    ;   sub_string(Text, _, 1, 0, "\r")
    ->  sub_string(Text, 0, _, 1, Line)
    ;   Line = Text
    ).

%!  read_sensor_block(+In, -Block) is det.
%
%   Block is sensors(Direction, X, Y, Obstacle) from the four lines of a
%   sensor block, or end_of_file when the server closed the connection
%   before the block (the end of the episode).  A block cut short or a
%   line that is not the expected number is a qbo_error/1.
read_sensor_block(In, Block) :-
    read_protocol_line(In, T1),
    (   T1 == end_of_file
    ->  Block = end_of_file
    ;   read_protocol_line(In, T2),
        read_protocol_line(In, T3),
        read_protocol_line(In, T4),
        sensor_value(1, 'Current_Direction', T1, D),
        sensor_value(2, 'Current_Xcoodination', T2, X),
        sensor_value(3, 'Current_Ycoodination', T3, Y),
        sensor_value(4, 'Object_exists', T4, Obj),
        obstacle_flag(T4, Obj),
        Block = sensors(D, X, Y, Obj)
    ).

%!  sensor_value(+N, +Label, +Line, -Value) is det.
%
%   Value is the finite number on line N of a sensor block.
sensor_value(N, Label, end_of_file, _) :-
    !,
    format(string(Msg),
           "sensor block cut short: the server closed the connection \c
            before line ~w (~w)", [N, Label]),
    throw(qbo_error(Msg)).
sensor_value(N, Label, Line, Value) :-
    number_line("sensor block line ~w (~w)"-[N, Label], Line, Value).

%!  number_line(+Where, +Line, -Value) is det.
%
%   Value is the finite number in the string Line, or a qbo_error/1 that says where
%   the line came from (Where is Format-Args, formatted only then) and
%   quotes it.
number_line(Where, Line, Value) :-
    (   text_number(Line, Value),
        finite(Value)
    ->  true
    ;   Where = Format-Args,
        format(string(Place), Format, Args),
        format(string(Msg), "~w is not a finite number: \"~w\"",
               [Place, Line]),
        throw(qbo_error(Msg))
    ).

%!  finite(+Number) is semidet.
%
%   True for an integer or a float that is neither NaN nor infinite
%   (SWI-Prolog reads `1.5NaN` and `1.0Inf` as numbers).
finite(Number) :-
    integer(Number),
    !.
finite(Number) :-
    float_class(Number, Class),
    Class \== nan,
    Class \== infinite.

%!  obstacle_flag(+Line, +Obj) is det.
%
%   Line 4 of a sensor block must be 0 or 1.
obstacle_flag(_Line, Obj) :-
    memberchk(Obj, [0, 1]),            % unification: 0.0 is not 0
    !.
obstacle_flag(Line, _Obj) :-
    format(string(Msg),
           "sensor block line 4 (Object_exists) is not 0 or 1: \"~w\"",
           [Line]),
    throw(qbo_error(Msg)).

%!  text_number(+Text, -Number) is semidet.
%
%   Number read from Text as number_codes/2 reads it; fails on anything
%   that is not a number.
text_number(Text, Number) :-
    catch(number_string(Number, Text), error(syntax_error(_), _), fail).

%!  look_answer(+T1, +T2, -Found, -Direction) is det.
%
%   The two-line reply to `looking_Qbo`: `true` or `false`, then the
%   target's direction.  The end of the stream before the reply ends the
%   episode (the server was stopped); anything else is a qbo_error/1.
look_answer(end_of_file, _, _, _) :-
    !,
    throw(qbo_end_of_episode).
look_answer(T1, T2, Found, Direction) :-
    atom_string(Found0, T1),
    (   memberchk(Found0, [true, false])
    ->  true
    ;   format(string(Msg),
               "looking_Qbo answer is neither true nor false: \"~w\"",
               [T1]),
        throw(qbo_error(Msg))
    ),
    (   T2 == end_of_file
    ->  throw(qbo_error("looking_Qbo answer cut short: the server closed \c
                         the connection before the direction line"))
    ;   number_line("looking_Qbo answer line 2 (direction)"-[], T2,
                    Direction)
    ),
    Found = Found0.

%!  log_sensors(+D, +X, +Y, +Obj) is det.
%
%   Print a sensor block as the paper's Fig. 4 does (its spelling kept).
log_sensors(D, X, Y, Obj) :-     % write/1, not format/2: it is the hot path
    write('Current_Direction '), write(D), nl,
    write('Current_Xcoodination '), write(X), nl,
    write('Current_Ycoodination '), write(Y), nl,
    write('Object_exists:0none,1exist '), write(Obj), nl.


                 /*******************************
                 *       ERRORS, EMBEDDING      *
                 *******************************/

:- multifile prolog:message//1.

prolog:message(qbo_error(Msg)) -->
    [ 'qbo decide.pl: ~w'-[Msg] ].

%!  run_top(+Host, +Port, -Error) is det.
%
%   top/2 for an embedding host (pyswip) that must not see Prolog halt:
%   Error is '' when top/2 succeeded, else its message as a string.
run_top(Host, Port, Error) :-
    catch(( top(Host, Port), Error = '' ), E, error_message(E, Error)).

%!  error_message(+Error, -Message) is det.
%
%   The one-line text of an exception: a qbo_error/1's own message, else
%   what SWI-Prolog prints for it (message_to_string/2).
error_message(qbo_error(Msg), Msg) :- !.
error_message(E, Msg) :-
    message_to_string(E, Msg).
