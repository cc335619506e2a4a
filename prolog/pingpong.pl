/*  pingpong.pl -- the ceiling for `make bench`: a bare one-line echo client.

    It connects as decide.pl does and answers each line with one line, with no
    decision making, so that its round trips per second bound what any
    line-by-line client can reach on this machine.
*/

:- use_module(library(socket)).
:- use_module(library(readutil)).

%!  pingpong(+Host, +Port) is det.
%
%   Answer every line from Host:Port with `pong` until the server closes.
pingpong(Host, Port) :-
    tcp_socket(S),
    tcp_connect(S, Host:Port, I, O),
    setup_call_cleanup(true, echo(I, O),
                       ( close(O, [force(true)]), close(I, [force(true)]) )).

echo(I, O) :-
    read_line_to_codes(I, Line),
    (   Line == end_of_file
    ->  true
    ;   write(O, pong), nl(O), flush_output(O),
        echo(I, O)
    ).
