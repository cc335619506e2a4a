/*  decide.plt -- plunit tests for decide.pl, one group per rule.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/decide.pl
*/

:- use_module(library(plunit)).
:- use_module(library(memfile)).

%   decide_with(+Answer, +Obj, -Op, -Printed): run the main rule of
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

test(first_call_is_none) :-
    decide:initialize,
    decide:search_target(12.5, 0.2, 0.6, Op, 0, user_input, user_output),
    assertion(Op == none),
    assertion(decide:initial_state(12.5, 0.2, 0.6)),
    assertion(\+ decide:first).

test(initialize_resets_state) :-
    decide:initialize,
    decide:search_target(1.0, 2.0, 3.0, _, 0, user_input, user_output),
    decide:initialize,
    assertion(decide:first),
    assertion(\+ decide:initial_state(_, _, _)).

:- end_tests(search_target_first_time).

:- begin_tests(search_target_main_rule).

test(found_and_obstacle_searches_toward_target) :-
    decide_with("true\n-18.9268259345\n", 1, Op, Sent, Printed),
    assertion(Op == search_Qbo(-18.9268259345)),
    assertion(Sent == "looking_Qbo\n"),
    assertion(Printed == "target found\n").

test(found_and_free_goes_forward_to_target) :-
    decide_with("true\n77.109001284\n", 0, Op, _, Printed),
    assertion(Op == forward_Qbo(77.109001284)),
    assertion(Printed == "target found\n").

test(not_found_goes_in_initial_direction) :-
    decide_with("false\n0.0\n", 0, Op, _, Printed),
    assertion(Op == forward_Qbo(10.0)),
    assertion(Printed == "target not found\n").

test(not_found_and_obstacle_searches_initial_direction) :-
    decide_with("false\n0.0\n", 1, Op, _, _),
    assertion(Op == search_Qbo(10.0)).

test(crlf_answer_is_accepted) :-
    decide_with("true\r\n5\r\n", 0, Op, _, _),
    assertion(Op == forward_Qbo(5)).

:- end_tests(search_target_main_rule).

:- begin_tests(go_forward).

test(obstacle_gives_search) :-
    decide:go_forward(0.0, 30.0, Op, 1),
    assertion(Op == search_Qbo(30.0)).

test(free_gives_forward) :-
    decide:go_forward(0.0, 30.0, Op, 0),
    assertion(Op == forward_Qbo(30.0)).

test(deterministic, [true(Op == forward_Qbo(1))]) :-
    decide:go_forward(0.0, 1, Op, 0).

:- end_tests(go_forward).

:- begin_tests(get_directions).

test(initial_direction) :-
    decide:initialize,
    decide:search_target(-42.0, 0.0, 0.0, _, 0, user_input, user_output),
    decide:get_directions(17.0, I),
    assertion(I == -42.0).

:- end_tests(get_directions).

:- begin_tests(wire_input).

read_block(Text, Block) :-
    setup_call_cleanup(open_string(Text, In),
                       decide:read_sensor_block(In, Block),
                       close(In)).

test(sensor_block) :-
    read_block("-0.56674860676\n0.421715378761\n0.365578144789\n0\n", B),
    assertion(B == sensors(-0.56674860676, 0.421715378761, 0.365578144789, 0)).

test(sensor_block_crlf) :-
    read_block("1.0\r\n2\r\n3.5e-3\r\n1\r\n", B),
    assertion(B == sensors(1.0, 2, 0.0035, 1)).

test(end_of_stream_ends_the_goal) :-
    read_block("", B),
    assertion(B == end_of_file).

%   error_message(:Goal, -Msg): Goal throws qbo_error(Msg).
error_message(Goal, Msg) :-
    catch((Goal, Msg = no_error), qbo_error(Msg), true).

test(not_a_number) :-
    error_message(read_block("abc\n1\n2\n0\n", _), Msg),
    assertion(Msg == "sensor block line 1 (Current_Direction) is not a \c
                      finite number: \"abc\"").

test(nan_is_not_a_number, [throws(qbo_error(_))]) :-
    read_block("1.5NaN\n1\n2\n0\n", _).

test(obstacle_flag_must_be_0_or_1) :-
    error_message(read_block("1.0\n1\n2\n0.0\n", _), Msg),
    assertion(Msg == "sensor block line 4 (Object_exists) is not 0 or 1: \"0.0\"").

test(block_cut_short) :-
    error_message(read_block("1.0\n2.0\n", _), Msg),
    assertion(sub_string(Msg, _, _, _, "cut short")),
    assertion(sub_string(Msg, _, _, _, "line 3")).

test(look_answer_neither_true_nor_false) :-
    error_message(decide:look_answer("maybe", "0.0", _, _), Msg),
    assertion(Msg == "looking_Qbo answer is neither true nor false: \"maybe\"").

test(look_direction_not_a_number) :-
    error_message(decide:look_answer("true", "north", _, _), Msg),
    assertion(sub_string(Msg, _, _, _, "\"north\"")).

test(look_answer_end_of_stream, [throws(qbo_end_of_episode)]) :-
    decide:look_answer(end_of_file, end_of_file, _, _).

:- end_tests(wire_input).
