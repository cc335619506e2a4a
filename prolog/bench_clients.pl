/*  bench_clients.pl -- the ceilings of `qbo bench --part protocol`.

    pingpong/2 answers every line with one line, no decision making: its
    round trips per second bound what any line-by-line client can reach on
    this machine (the wire's ceiling).

    minimal_client/2 is the least a decision program can do and still speak
    the protocol as decide.pl does each cycle (docs/reference/protocol.md):
    read a sensor block's four numbers, ask looking_Qbo, read its two lines,
    send forward_Qbo(D) toward what it said; no log, no checks, no beliefs.
    What decide.pl spends beyond it is its own (qbo_wire.pl's parsing and
    checking, its log, its decisions), not the wire's or the server's.
*/

:- use_module(library(socket)).
:- use_module(library(readutil)).

%!  pingpong(+Host, +Port) is det.
%
%   Answer every line from Host:Port with `pong` until the server closes.
pingpong(Host, Port) :-
    connected(Host, Port, echo).

%!  minimal_client(+Host, +Port) is det.
%
%   Play decision cycles against the server at Host:Port until it closes.
minimal_client(Host, Port) :-
    connected(Host, Port, cycles).

connected(Host, Port, Goal) :-
    tcp_socket(S),
    tcp_connect(S, Host:Port, I, O),
    setup_call_cleanup(true, call(Goal, I, O),
                       ( close(O, [force(true)]), close(I, [force(true)]) )).

echo(I, O) :-
    read_line_to_codes(I, Line),
    (   Line == end_of_file
    ->  true
    ;   write(O, pong), nl(O), flush_output(O),
        echo(I, O)
    ).

cycles(I, O) :-
    read_line_to_string(I, First),
    (   First == end_of_file
    ->  true
    ;   number_string(_Direction, First),
        numbers(I, 3),
        format(O, "looking_Qbo~n", []),
        flush_output(O),
        read_line_to_string(I, _Found),
        read_line_to_string(I, Bearing),
        (   Bearing == end_of_file              % the episode ended in the reply
        ->  true
        ;   number_string(D, Bearing),
            format(O, "forward_Qbo(~w)~n", [D]),
            flush_output(O),
            cycles(I, O)
        )
    ).

numbers(_, 0) :- !.
numbers(I, N) :-
    read_line_to_string(I, Line),
    number_string(_, Line),
    N1 is N - 1,
    numbers(I, N1).
