/*  decide.plt -- plunit tests for decide.pl, one group per rule.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/decide.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.
*/

:- use_module(library(plunit)).
:- use_module(library(memfile)).

%   decide_with(+Answer, +Obj, -Op, -Sent, -Printed): run the main rule of
%   search_target/7 against a server whose looking_Qbo answer is Answer,
%   after a first block that recorded the initial direction 10.0.
decide_with(Answer, Obj, Op, Sent, Printed) :-
    decide:initialize,
    decide:search_target(10.0, 0.5, 0.25, none, 0, user_input, user_output),
    open_string(Answer, In),
    new_memory_file(Mem),
    open_memory_file(Mem, write, Out),
    with_output_to(string(Printed),
                   decide:search_target(-3.0, 1.0, 0.0, Op, Obj, In, Out)),
    close(Out),
    memory_file_to_string(Mem, Sent),
    close(In).

:- begin_tests(search_target_first_time).

test(first_call_is_none, Op == none) :-
    decide:initialize,
    decide:search_target(12.5, 0.2, 0.6, Op, 0, user_input, user_output).

test(first_call_records_the_initial_state, State == initial_state(12.5, 0.2, 0.6)) :-
    decide:initialize,
    decide:search_target(12.5, 0.2, 0.6, _, 0, user_input, user_output),
    State = initial_state(_, _, _),
    decide:State.

test(first_call_retracts_first, fail) :-
    decide:initialize,
    decide:search_target(12.5, 0.2, 0.6, _, 0, user_input, user_output),
    decide:first.

test(initialize_resets_state, States-First == []-true) :-
    decide:initialize,
    decide:search_target(1.0, 2.0, 3.0, _, 0, user_input, user_output),
    decide:initialize,
    findall(D, decide:initial_state(D, _, _), States),
    ( decide:first -> First = true ; First = false ).

:- end_tests(search_target_first_time).

:- begin_tests(search_target_main_rule).

test(found_and_obstacle_searches_toward_target,
     Op-Sent-Printed == search_Qbo(-18.9268259345)-"looking_Qbo\n"-"target found\n") :-
    decide_with("true\n-18.9268259345\n", 1, Op, Sent, Printed).

test(found_and_free_goes_forward_to_target,
     Op-Printed == forward_Qbo(77.109001284)-"target found\n") :-
    decide_with("true\n77.109001284\n", 0, Op, _, Printed).

test(not_found_goes_in_initial_direction,
     Op-Printed == forward_Qbo(10.0)-"target not found\n") :-
    decide_with("false\n0.0\n", 0, Op, _, Printed).

test(not_found_and_obstacle_searches_initial_direction, Op == search_Qbo(10.0)) :-
    decide_with("false\n0.0\n", 1, Op, _, _).

test(crlf_answer_is_accepted, Op == forward_Qbo(5)) :-
    decide_with("true\r\n5\r\n", 0, Op, _, _).

:- end_tests(search_target_main_rule).

:- begin_tests(go_forward).

test(obstacle_gives_search, Op == search_Qbo(30.0)) :-
    decide:go_forward(0.0, 30.0, Op, 1).

test(free_gives_forward, Op == forward_Qbo(30.0)) :-
    decide:go_forward(0.0, 30.0, Op, 0).

test(deterministic, Op == forward_Qbo(1)) :-  % plunit warns on a choicepoint left
    decide:go_forward(0.0, 1, Op, 0).

:- end_tests(go_forward).

:- begin_tests(get_directions).

test(initial_direction, I == -42.0) :-
    decide:initialize,
    decide:search_target(-42.0, 0.0, 0.0, _, 0, user_input, user_output),
    decide:get_directions(17.0, I).

:- end_tests(get_directions).

:- begin_tests(wire_input).

read_block(Text, Block) :-
    setup_call_cleanup(open_string(Text, In),
                       decide:read_sensor_block(In, Block),
                       close(In)).

%   error_message(:Goal, -Msg): Goal throws qbo_error(Msg).
error_message(Goal, Msg) :-
    catch((Goal, Msg = no_error), qbo_error(Msg), true).

test(sensor_block, B == sensors(-0.56674860676, 0.421715378761, 0.365578144789, 0)) :-
    read_block("-0.56674860676\n0.421715378761\n0.365578144789\n0\n", B).

test(sensor_block_crlf, B == sensors(1.0, 2, 0.0035, 1)) :-
    read_block("1.0\r\n2\r\n3.5e-3\r\n1\r\n", B).

test(end_of_stream_ends_the_goal, B == end_of_file) :-
    read_block("", B).

test(not_a_number,
     Msg == "sensor block line 1 (Current_Direction) is not a finite number: \"abc\"") :-
    error_message(read_block("abc\n1\n2\n0\n", _), Msg).

test(nan_is_not_a_number, [throws(qbo_error(_))]) :-
    read_block("1.5NaN\n1\n2\n0\n", _).

test(obstacle_flag_must_be_0_or_1,
     Msg == "sensor block line 4 (Object_exists) is not 0 or 1: \"0.0\"") :-
    error_message(read_block("1.0\n1\n2\n0.0\n", _), Msg).

test(block_cut_short, Msg == "sensor block cut short: the server closed the connection \c
                              before line 3 (Current_Ycoodination)") :-
    error_message(read_block("1.0\n2.0\n", _), Msg).

test(look_answer_neither_true_nor_false,
     Msg == "looking_Qbo answer is neither true nor false: \"maybe\"") :-
    error_message(decide:look_answer("maybe", "0.0", _, _), Msg).

test(look_direction_not_a_number,
     Msg == "looking_Qbo answer line 2 (direction) is not a finite number: \"north\"") :-
    error_message(decide:look_answer("true", "north", _, _), Msg).

test(look_answer_end_of_stream, [throws(qbo_end_of_episode)]) :-
    decide:look_answer(end_of_file, end_of_file, _, _).

:- end_tests(wire_input).

:- begin_tests(busy_server).

busy_text(Text, Busy) :-
    setup_call_cleanup(open_string(Text, In),
                       ( decide:busy(In) -> Busy = true ; Busy = false ),
                       close(In)).

test(busy_line_is_busy, Busy == true) :-
    busy_text("busy\n", Busy).

test(busy_without_newline_is_busy, Busy == true) :-
    busy_text("busy", Busy).

test(sensor_block_is_not_busy, Busy == false) :-
    busy_text("0.0\n0.0\n0.0\n0\n", Busy).

test(peek_leaves_the_block_to_read, B == sensors(0.0, 0.0, 0.0, 0)) :-
    setup_call_cleanup(open_string("0.0\n0.0\n0.0\n0\n", In),
                       ( \+ decide:busy(In), decide:read_sensor_block(In, B) ),
                       close(In)).

test(error_message_of_a_prolog_error,
     Msg == "Type error: `integer' expected, found `a' (an atom)") :-
    decide:error_message(error(type_error(integer, a), _), Msg).

:- end_tests(busy_server).
