/*  minimal_client.pl -- the ceiling for decide.pl in `qbo bench --part protocol`.

    The least a decision program can do and still speak the protocol as
    decide.pl does each cycle (docs/reference/protocol.md): read a sensor
    block's four numbers, ask looking_Qbo, read its two lines, send
    forward_Qbo(D) toward what it said; no log, no checks, no beliefs.  What
    decide.pl spends beyond this client is its own cost (qbo_wire.pl's parsing
    and checking, its log, its decisions), not the wire's or the server's.
*/

:- use_module(library(socket)).
:- use_module(library(readutil)).

%!  minimal_client(+Host, +Port) is det.
%
%   Play decision cycles against the server at Host:Port until it closes.
minimal_client(Host, Port) :-
    tcp_socket(S),
    tcp_connect(S, Host:Port, I, O),
    setup_call_cleanup(true, cycles(I, O),
                       ( close(O, [force(true)]), close(I, [force(true)]) )).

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
