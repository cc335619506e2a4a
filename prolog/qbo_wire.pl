/** <module> The Q.bo wire protocol v1, for any decision program

The client side of ../shared/PROTOCOL.md: connect to the atomic-action
server, read sensor blocks, send operators, ask `looking_Qbo`, close.
decide.pl (the paper's program), beliefs.pl and the programs under
examples/ all speak through it, so that a decision program is only its
decisions.  A decision program defines top(+Host, +Port) and is started
as

    $ swipl -g 'top(localhost,50001)' -t halt my_program.pl

The smallest use (examples/last_seen.pl is a whole program):

    top(Host, Port) :-
        qbo_episode(Host, Port, turns).

    turns(In, Out) :-
        qbo_read_block(In, Block),
        (   Block == end_of_file               % the server ended the episode
        ->  true
        ;   ...choose Operator, maybe after qbo_look(In, Out, Found, Dir)...,
            qbo_send(Out, Operator),
            turns(In, Out)
        ).

Errors are qbo_error(Message) exceptions with a one-line message; the
server closing the connection where a looking_Qbo reply should be is
qbo_end_of_episode, which qbo_episode/3 turns into success.
*/

:- module(qbo_wire,
          [ qbo_episode/3,          % +Host, +Port, :Goal
            qbo_connect/4,          % +Host, +Port, -In, -Out
            qbo_close/2,            % +In, +Out
            qbo_read_block/2,       % +In, -Block
            qbo_look/4,             % +In, +Out, -Found, -Direction
            qbo_send/2,             % +Out, +Operator
            qbo_log_block/1,        % +Block
            qbo_error_message/2,    % +Error, -Message
            qbo_run/2               % :Goal, -Error
          ]).

:- use_module(library(socket)).
:- use_module(library(readutil)).

:- meta_predicate
    qbo_episode(+, +, 2),
    qbo_run(0, -).

%!  connect_attempts(-Count, -PauseSeconds) is det.
%
%   How hard qbo_connect/4 tries a refused connection, or a server busy
%   with another client: 10 tries 0.5 s apart, about 5 s in all, so that a
%   client started just before its server (or just as the previous
%   client leaves) still finds it.
connect_attempts(10, 0.5).


                 /*******************************
                 *          AN EPISODE          *
                 *******************************/

%!  qbo_episode(+Host, +Port, :Goal) is det.
%
%   Connect to the server at Host:Port and run call(Goal, In, Out) on the
%   connection's streams, which are closed however Goal ends.  Succeeds
%   when Goal succeeds or the server ends the episode in the middle of a
%   looking_Qbo reply (qbo_end_of_episode).
qbo_episode(Host, Port, Goal) :-
    qbo_connect(Host, Port, In, Out),
    prompt(_, ''),
    setup_call_cleanup(
        true,
        catch(call(Goal, In, Out), qbo_end_of_episode, true),
        qbo_close(In, Out)).

%!  qbo_connect(+Host, +Port, -In, -Out) is det.
%
%   tcp_connect/4, retried per connect_attempts/2 while the server refuses
%   or answers `busy` (PROTOCOL.md: it serves one client at a time); then
%   qbo_error/1.
qbo_connect(Host, Port, In, Out) :-
    must_be(atomic, Host),
    must_be(between(0, 65535), Port),
    connect_attempts(Tries, Pause),
    connect(Host, Port, Tries, Pause, In, Out).

%!  connect(+Host, +Port, +Tries, +Pause, -In, -Out) is det.
connect(Host, Port, Tries, Pause, I, O) :-
    tcp_socket(S0),
    catch(tcp_connect(S0, Host:Port, I0, O0), error(Error, _), true),
    (   var(Error)
    ->  (   busy(I0)
        ->  qbo_close(I0, O0),
            Why = "the action server is busy with another client"
        ;   I = I0, O = O0
        )
    ;   tcp_close_socket(S0),
        error_text(Error, Why)
    ),
    (   nonvar(I)
    ->  true
    ;   Tries > 1
    ->  sleep(Pause),
        Left is Tries - 1,
        connect(Host, Port, Left, Pause, I, O)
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
%   for qbo_read_block/2 (its first block is longer than 5 characters).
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

%!  qbo_close(+In, +Out) is det.
%
%   Close both halves of the connection even when the peer is gone.
qbo_close(I, O) :-
    close(O, [force(true)]),
    close(I, [force(true)]).


                 /*******************************
                 *     WHAT THE SERVER SENDS    *
                 *******************************/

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

%!  qbo_read_block(+In, -Block) is det.
%
%   Block is sensors(Direction, X, Y, Obstacle) from the four lines of a
%   sensor block, or end_of_file when the server closed the connection
%   before the block (the end of the episode).  A block cut short or a
%   line that is not the expected number is a qbo_error/1.
qbo_read_block(In, Block) :-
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
%   Value is the finite number in the string Line, or a qbo_error/1 that
%   says where the line came from (Where is Format-Args, formatted only
%   then) and quotes it.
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


                 /*******************************
                 *      WHAT THE CLIENT SENDS   *
                 *******************************/

%!  qbo_look(+In, +Out, -Found, -Direction) is det.
%
%   Send `looking_Qbo` (look around for the target while moving the head)
%   and read the reply: Found is `true` or `false`, Direction the
%   target's absolute direction in degrees (0.0 when not found).
qbo_look(In, Out, Found, Direction) :-
    write(Out, looking_Qbo), nl(Out), flush_output(Out),
    read_protocol_line(In, T1),
    read_protocol_line(In, T2),
    look_answer(T1, T2, Found, Direction).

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

%!  qbo_send(+Out, +Operator) is det.
%
%   Send one operator line: none, forward_Qbo(D) or search_Qbo(D) (D a
%   number, degrees).  The operator is also printed on standard output,
%   as the paper's Fig. 4 log does.
qbo_send(Out, Operator) :-
    must_be(ground, Operator),
    write(Operator), nl, flush_output,
    write(Out, Operator), nl(Out),
    flush_output(Out).

%!  qbo_log_block(+Block) is det.
%
%   Print a sensor block as the paper's Fig. 4 does (its spelling kept).
qbo_log_block(sensors(D, X, Y, Obj)) :-   % write/1, not format/2: the hot path
    write('Current_Direction '), write(D), nl,
    write('Current_Xcoodination '), write(X), nl,
    write('Current_Ycoodination '), write(Y), nl,
    write('Object_exists:0none,1exist '), write(Obj), nl.


                 /*******************************
                 *            ERRORS            *
                 *******************************/

:- multifile prolog:message//1.

prolog:message(qbo_error(Msg)) -->
    [ 'qbo: ~w'-[Msg] ].
prolog:message(goal_failed(Goal)) -->
    [ 'qbo: the decision program''s goal failed: ~q'-[Goal] ].

%!  qbo_error_message(+Error, -Message) is det.
%
%   The one-line text of an exception: a qbo_error/1's own message, else
%   what SWI-Prolog prints for it (message_to_string/2).
qbo_error_message(qbo_error(Msg), Msg) :- !.
qbo_error_message(E, Msg) :-
    message_to_string(E, Msg).

%!  qbo_run(:Goal, -Error) is det.
%
%   Run a decision program's Goal (its top/2 or mission/3) for an
%   embedding host that must not see Prolog halt (pyswip, in the server's
%   process): Error is '' when Goal succeeded, else the one-line message of
%   the exception it raised (qbo_error_message/2), or of its failure.
qbo_run(Goal, Error) :-
    catch(( call(Goal) -> Error = '' ; qbo_error_message(goal_failed(Goal), Error) ),
          E, qbo_error_message(E, Error)).
