/*  qbo_wire.plt -- plunit tests for qbo_wire.pl, the client side of the protocol.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/qbo_wire.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.
*/

:- use_module(library(plunit)).
:- use_module(library(yall)).

:- begin_tests(wire_input).

read_block(Text, Block) :-
    setup_call_cleanup(open_string(Text, In),
                       qbo_wire:qbo_read_block(In, Block),
                       close(In)).

%   error_message(:Goal, -Msg): Goal throws an error whose line is Msg.
error_message(Goal, Msg) :-
    catch((Goal, Msg = no_error), E, qbo_wire:qbo_error_message(E, Msg)).

test(sensor_block, B == sensors(-0.56674860676, 0.421715378761, 0.365578144789, 0)) :-
    read_block("-0.56674860676\n0.421715378761\n0.365578144789\n0\n", B).

test(sensor_block_crlf, B == sensors(1.0, 2, 0.0035, 1)) :-
    read_block("1.0\r\n2\r\n3.5e-3\r\n1\r\n", B).

test(end_of_stream_ends_the_goal, B == end_of_file) :-
    read_block("", B).

test(logged_block_prints_the_servers_text,
     Log-B == "Current_Direction 1.0e-05\nCurrent_Xcoodination 2\n\c
               Current_Ycoodination -0.365578144789\nObject_exists:0none,1exist 1\n"-
              sensors(1.0e-5, 2, -0.365578144789, 1)) :-
    with_output_to(string(Log),
                   setup_call_cleanup(open_string("1.0e-05\n2\n-0.365578144789\n1\n", In),
                                      qbo_wire:qbo_read_logged_block(In, B),
                                      close(In))).

test(logged_end_of_stream_prints_nothing, Log-B == ""-end_of_file) :-
    with_output_to(string(Log),
                   setup_call_cleanup(open_string("", In),
                                      qbo_wire:qbo_read_logged_block(In, B),
                                      close(In))).

test(not_a_number,
     Msg == "sensor block line 1 (Current_Direction) is not a finite number: \"abc\"") :-
    error_message(read_block("abc\n1\n2\n0\n", _), Msg).

test(nan_is_not_a_number, [throws(error(qbo_protocol(_), _))]) :-
    read_block("1.5NaN\n1\n2\n0\n", _).

test(a_rational_is_not_a_number_of_the_protocol,
     Msg == "sensor block line 2 (Current_Xcoodination) is not a finite number: \"1r3\"") :-
    error_message(read_block("1.0\n1r3\n2\n0\n", _), Msg).

test(obstacle_flag_must_be_0_or_1,
     Msg == "sensor block line 4 (Object_exists) is not 0 or 1: \"0.0\"") :-
    error_message(read_block("1.0\n1\n2\n0.0\n", _), Msg).

test(block_cut_short, Msg == "sensor block cut short: the server closed the connection \c
                              before line 3 (Current_Ycoodination)") :-
    error_message(read_block("1.0\n2.0\n", _), Msg).

test(look_answer_neither_true_nor_false,
     Msg == "looking_Qbo answer is neither true nor false: \"maybe\"") :-
    error_message(qbo_wire:look_answer("maybe", "0.0", _, _), Msg).

test(look_direction_not_a_number,
     Msg == "looking_Qbo answer line 2 (direction) is not a finite number: \"north\"") :-
    error_message(qbo_wire:look_answer("true", "north", _, _), Msg).

test(look_answer_end_of_stream, [throws(qbo_end_of_episode)]) :-
    qbo_wire:look_answer(end_of_file, end_of_file, _, _).

:- end_tests(wire_input).

:- begin_tests(busy_server).

busy_text(Text, Busy) :-
    setup_call_cleanup(open_string(Text, In),
                       ( qbo_wire:busy(In) -> Busy = true ; Busy = false ),
                       close(In)).

test(busy_line_is_busy, Busy == true) :-
    busy_text("busy\n", Busy).

test(busy_without_newline_is_busy, Busy == true) :-
    busy_text("busy", Busy).

test(sensor_block_is_not_busy, Busy == false) :-
    busy_text("0.0\n0.0\n0.0\n0\n", Busy).

test(peek_leaves_the_block_to_read, B == sensors(0.0, 0.0, 0.0, 0)) :-
    setup_call_cleanup(open_string("0.0\n0.0\n0.0\n0\n", In),
                       ( \+ qbo_wire:busy(In), qbo_wire:qbo_read_block(In, B) ),
                       close(In)).

test(error_message_of_a_prolog_error,
     Msg == "Type error: `integer' expected, found `a' (an atom)") :-
    qbo_wire:qbo_error_message(error(type_error(integer, a), _), Msg).

:- end_tests(busy_server).

:- begin_tests(errors).

test(an_error_is_a_term_that_says_what, E == not_a_number(sensor_line(2, 'Current_Xcoodination'),
                                                         "x")) :-
    catch(setup_call_cleanup(open_string("1.0\nx\n2\n0\n", In),
                             qbo_wire:qbo_read_block(In, _), close(In)),
          error(qbo_protocol(E), _), true).

test(printed_as_one_line_with_qbo, Line == "qbo: looking_Qbo answer is neither true nor \c
                                            false: \"maybe\"") :-
    message_to_string(error(qbo_protocol(look_not_boolean("maybe")), _), Line).

test(a_refused_connection_says_why_and_how_hard_it_tried,
     Msg == "cannot connect to the action server at localhost:1: the action server is \c
             busy with another client (10 tries, 0.5 s apart)") :-
    qbo_wire:qbo_error_message(error(qbo_cannot_connect(localhost, 1, busy, 10, 0.5), _),
                               Msg).

test(kinds_for_a_host, Kinds == [cannot_connect, protocol_error, error]) :-
    maplist([E, K]>>(qbo_wire:qbo_error_kind(E, K)),
            [error(qbo_cannot_connect(h, 1, busy, 1, 0), _),
             error(qbo_protocol(look_cut_short), _),
             error(type_error(integer, a), _)], Kinds).

test(qbo_run_gives_the_kind_and_the_line, Kind-Msg == protocol_error-"looking_Qbo answer \c
     cut short: the server closed the connection before the direction line") :-
    qbo_wire:qbo_run(throw(error(qbo_protocol(look_cut_short), _)), Kind, Msg).

test(qbo_run_of_a_goal_that_fails, Kind == failed) :-
    qbo_wire:qbo_run(fail, Kind, _).

:- end_tests(errors).
