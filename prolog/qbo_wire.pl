/** <module> The Q.bo wire protocol v1, for any decision program

The client side of the protocol (docs/reference/protocol.md): connect to the atomic-action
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

Errors are SWI-Prolog's error(Formal, Context) terms whose Formal says
what went wrong (the ERRORS section), printed as one line by message//1;
the server closing the connection where a looking_Qbo reply should be
is qbo_end_of_episode, which qbo_episode/3 turns into success.
*/

:- module(qbo_wire,
          [ qbo_episode/3,          % +Host, +Port, :Goal
            qbo_connect/4,          % +Host, +Port, -In, -Out
            qbo_close/2,            % +In, +Out
            qbo_read_block/2,       % +In, -Block
            qbo_read_logged_block/2, % +In, -Block
            qbo_look/4,             % +In, +Out, -Found, -Direction
            qbo_send/2,             % +Out, +Operator
            qbo_log_block/1,        % +Block
            qbo_error_message/2,    % +Error, -Message
            qbo_error_kind/2,       % +Error, -Kind
            qbo_run/3,              % :Goal, -Kind, -Error
            qbo_main/1,             % :Goal
            exit_status/2           % ?Kind, ?Status
          ]).

:- use_module(library(socket)).
:- use_module(library(readutil)).

:- meta_predicate
    qbo_episode(+, +, 2),
    qbo_run(0, -, -),
    qbo_main(0).

%!  connect_attempts(-Count, -PauseSeconds) is det.
%
%   How hard qbo_connect/4 tries a refused connection, or a server busy
%   with another client: 10 tries 0.5 s apart, so that a client started
%   just before its server, or as the previous client leaves, finds it.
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
%   The log (user_output) is fully buffered meanwhile, flushed after each
%   line to the server (qbo_look/4, qbo_send/2), while the server works: a
%   system call a log line was a third of decide.pl's cost (`qbo bench
%   --part protocol`).
qbo_episode(Host, Port, Goal) :-
    qbo_connect(Host, Port, In, Out),
    prompt(_, ''),
    stream_property(user_output, buffer(Buffering)),
    setup_call_cleanup(
        set_stream(user_output, buffer(full)),
        catch(call(Goal, In, Out), qbo_end_of_episode, true),
        ( flush_output(user_output), set_stream(user_output, buffer(Buffering)),
          qbo_close(In, Out) )).

%!  qbo_connect(+Host, +Port, -In, -Out) is det.
%
%   tcp_connect/4, retried per connect_attempts/2 while the server refuses
%   or answers `busy` (the protocol: it serves one client at a time);
%   then error(qbo_cannot_connect(...), _).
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
            Why = busy
        ;   I = I0, O = O0
        )
    ;   tcp_close_socket(S0),
        error_text(Error, Text),
        Why = socket(Text)
    ),
    (   nonvar(I)
    ->  true
    ;   Tries > 1
    ->  sleep(Pause),
        Left is Tries - 1,
        connect(Host, Port, Left, Pause, I, O)
    ;   connect_attempts(All, _),
        throw(error(qbo_cannot_connect(Host, Port, Why, All, Pause),
                    context(qbo_connect/4, _)))
    ).

%!  busy(+In) is semidet.
%
%   The server's first line is `busy`: it is serving another client and
%   has closed this connection.  Peeks only, so a sensor block is left
%   for qbo_read_block/2 (its first block is longer than 5 characters).
busy(In) :-
    catch(peek_string(In, 5, Start), error(_, _), fail),
    memberchk(Start, ["busy\n", "busy\r", "busy"]).  % the last: the end of the stream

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

%!  qbo_read_block(+In, -Block) is det.
%
%   Block is sensors(Direction, X, Y, Obstacle) from the four lines of a
%   sensor block, or end_of_file when the server closed the connection
%   before the block (the end of the episode).  A block cut short or a
%   line that is not the expected number is an error(qbo_protocol(_), _).
%   read_line_to_string/2 strips a line's `\n`, and the `\r` before it
%   (docs/reference/protocol.md: a reader also accepts CR-LF).
qbo_read_block(In, Block) :-
    read_block(In, Block, _Lines).

%!  qbo_read_logged_block(+In, -Block) is det.
%
%   qbo_read_block/2, and the block printed by qbo_log_block/1 from the
%   server's lines: writing a float again costs more than reading it, and
%   the server's numbers are the shortest that read back, as write/1's.
qbo_read_logged_block(In, Block) :-
    read_block(In, Block, Lines),
    (   Block == end_of_file
    ->  true
    ;   qbo_log_block(Lines)
    ).

%   read_block(+In, -Block, -Lines): Lines are sensors(T1, T2, T3, T4).
read_block(In, Block, sensors(T1, T2, T3, T4)) :-
    read_line_to_string(In, T1),
    (   T1 == end_of_file
    ->  Block = end_of_file
    ;   read_line_to_string(In, T2),
        read_line_to_string(In, T3),
        read_line_to_string(In, T4),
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
    protocol_error(block_cut_short(N, Label)).
sensor_value(N, Label, Line, Value) :-
    number_line(sensor_line(N, Label), Line, Value).

%!  number_line(+Where, +Line, -Value) is det.
%
%   Value is the finite number in the string Line, or a protocol error
%   that says where the line came from (Where: sensor_line(N, Label) or
%   look_direction) and quotes it.
number_line(Where, Line, Value) :-
    (   atom_number(Line, Value),       % fails, not throws, on other text
        finite(Value)
    ->  true
    ;   protocol_error(not_a_number(Where, Line))
    ).

%!  finite(+Number) is semidet.
%
%   True for an integer or a float that is neither NaN nor infinite
%   (SWI-Prolog reads `1.5NaN` and `1.0Inf` as numbers, and `1r3` as a
%   rational, which is not one of the protocol's).
finite(Number) :-
    integer(Number),
    !.
finite(Number) :-
    float(Number),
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
    protocol_error(not_an_obstacle_flag(Line)).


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
    flush_output(user_output),          % while the server looks
    read_line_to_string(In, T1),
    read_line_to_string(In, T2),
    look_answer(T1, T2, Found, Direction).

%!  look_answer(+T1, +T2, -Found, -Direction) is det.
%
%   The two-line reply to `looking_Qbo`: `true` or `false`, then the
%   target's direction.  The end of the stream before the reply ends the
%   episode (the server was stopped); anything else is a protocol error.
look_answer(end_of_file, _, _, _) :-
    !,
    throw(qbo_end_of_episode).
look_answer(T1, T2, Found, Direction) :-
    atom_string(Found0, T1),
    (   memberchk(Found0, [true, false])
    ->  true
    ;   protocol_error(look_not_boolean(T1))
    ),
    (   T2 == end_of_file
    ->  protocol_error(look_cut_short)
    ;   number_line(look_direction, T2, Direction)
    ),
    Found = Found0.

%!  qbo_send(+Out, +Operator) is det.
%
%   Send one operator line: none, forward_Qbo(D) or search_Qbo(D) (D a
%   number, degrees); then print it on standard output, as the paper's
%   Fig. 4 log does, while the server acts.
qbo_send(Out, Operator) :-
    must_be(ground, Operator),
    write(Out, Operator), nl(Out),
    flush_output(Out),
    write(Operator), nl,
    flush_output(user_output).

%!  qbo_log_block(+Block) is det.
%
%   Print a sensor block as the paper's Fig. 4 does (its spelling kept),
%   its values numbers or the text of the server's lines.
qbo_log_block(sensors(D, X, Y, Obj)) :-  % one write, not format/2: the hot path
    atomics_to_string(['Current_Direction ', D, '\nCurrent_Xcoodination ', X,
                       '\nCurrent_Ycoodination ', Y,
                       '\nObject_exists:0none,1exist ', Obj, '\n'], Lines),
    write(Lines).


                 /*******************************
                 *            ERRORS            *
                 *******************************/

%   Every error here is error(Formal, Context), as SWI-Prolog's own, with
%   one of two Formal terms, rendered by message//1 as one line ("qbo: ..."):
%
%     - qbo_cannot_connect(Host, Port, Why, Tries, Pause): Why is busy (the
%       server serves another client) or socket(Text);
%     - qbo_protocol(What), what the server sent broke the protocol:
%       block_cut_short(Line, Label), the server closed before line Line;
%       not_a_number(Where, Text), Where is sensor_line(N, Label) or
%       look_direction; not_an_obstacle_flag(Text), line 4 of a block is
%       not 0 or 1; look_not_boolean(Text) or look_cut_short, a bad
%       looking_Qbo reply.

%!  protocol_error(+What) is det.
%
%   Throw error(qbo_protocol(What), _): the server's lines broke the
%   protocol.
protocol_error(What) :-
    throw(error(qbo_protocol(What), _)).

:- multifile prolog:message//1.

prolog:message(error(qbo_cannot_connect(Host, Port, Why, Tries, Pause), _)) -->
    [ 'qbo: cannot connect to the action server at ~w:~w: '-[Host, Port] ],
    why_not_connected(Why),
    [ ' (~w tries, ~w s apart)'-[Tries, Pause] ].
prolog:message(error(qbo_protocol(What), _)) -->
    [ 'qbo: ' ], protocol_message(What).
prolog:message(goal_failed(Goal)) -->
    [ 'qbo: the decision program''s goal failed: ~q'-[Goal] ].

%!  protocol_message(+What)// is det.
%
%   The one line of a protocol error, as message//1 parts.
protocol_message(block_cut_short(N, Label)) -->
    [ 'sensor block cut short: the server closed the connection before line ~w (~w)'-
      [N, Label] ].
protocol_message(not_a_number(Where, Text)) -->
    where(Where),
    [ ' is not a finite number: "~w"'-[Text] ].
protocol_message(not_an_obstacle_flag(Text)) -->
    [ 'sensor block line 4 (Object_exists) is not 0 or 1: "~w"'-[Text] ].
protocol_message(look_not_boolean(Text)) -->
    [ 'looking_Qbo answer is neither true nor false: "~w"'-[Text] ].
protocol_message(look_cut_short) -->
    [ 'looking_Qbo answer cut short: the server closed the connection before the \c
       direction line' ].

why_not_connected(busy) --> [ 'the action server is busy with another client' ].
why_not_connected(socket(Text)) --> [ '~w'-[Text] ].

where(sensor_line(N, Label)) --> [ 'sensor block line ~w (~w)'-[N, Label] ].
where(look_direction) --> [ 'looking_Qbo answer line 2 (direction)' ].

%!  qbo_error_kind(+Exception, -Kind) is det.
%
%   What an exception says happened, for a host that reads a status
%   (server/wire/decision_client.py): cannot_connect, protocol_error (what
%   the server sent broke docs/reference/protocol.md) or error (anything else).
qbo_error_kind(error(qbo_cannot_connect(_, _, _, _, _), _), cannot_connect) :- !.
qbo_error_kind(error(qbo_protocol(_), _), protocol_error) :- !.
qbo_error_kind(_, error).

%!  qbo_error_message(+Error, -Message) is det.
%
%   The one-line text of an exception: a connection's or protocol
%   error's line without its "qbo: ", else what SWI-Prolog prints for it (message_to_string/2).
qbo_error_message(E, Message) :-
    qbo_error_kind(E, Kind),
    Kind \== error,
    !,
    message_to_string(E, Line),
    string_concat("qbo: ", Message, Line).
qbo_error_message(E, Message) :-
    message_to_string(E, Message).

%!  qbo_run(:Goal, -Kind, -Error) is det.
%
%   Run a decision program's Goal (its top/2 or mission/3) for an
%   embedding host that must not see Prolog halt (pyswip, in the server's
%   process): Kind is ok and Error '' when Goal succeeded, else Kind is
%   qbo_error_kind/2's (or failed) and Error the one-line message.
qbo_run(Goal, Kind, Error) :-
    catch(( call(Goal)
          ->  Kind = ok, Error = ''
          ;   Kind = failed, qbo_error_message(goal_failed(Goal), Error)
          ),
          E, ( qbo_error_kind(E, Kind), qbo_error_message(E, Error) )).

%!  qbo_main(:Goal) is det.
%
%   Run Goal as a program's main goal, `swipl -g 'qbo_main(top(H, P))' -t
%   halt`: on an exception, print its message and halt with the status of
%   its kind (exit_status/2), so that a host reads what went wrong from the
%   exit status, not from the text.
qbo_main(Goal) :-
    catch(( call(Goal) -> true ; throw(goal_failed(Goal)) ),
          E, ( print_message(error, E),
               qbo_error_kind(E, Kind), exit_status(Kind, Status), halt(Status) )).

%!  exit_status(?Kind, ?Status) is nondet.
%
%   The exit status of a program that qbo_main/1 ran, per kind of error.
exit_status(error, 1).
exit_status(cannot_connect, 3).
exit_status(protocol_error, 4).
