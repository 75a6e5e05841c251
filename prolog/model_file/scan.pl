:- module(model_scan,
          [ check_text/2,               % +Abs, +File
            max_nesting/1               % -Depth
          ]).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(yall)).
:- use_module(library(pure_input), [stream_to_lazy_list/2]).
:- use_module(errors, [model_error/3]).

/** <module> Model files: the byte scan before they are read

A model file is read as terms (model_file/read.pl), and read_term/3 recurses in C for
every bracket: a term nested some ten thousand deep overflows the C stack, which under
janus is a crash of the whole process rather than an error. So the text is scanned,
byte by byte, before it is read: it must be UTF-8 and nest brackets at most
max_nesting/1 deep outside quotes and comments.

The scan knows the lexical structure of Prolog text only as far as brackets can hide
in it: quoted text (with its escapes, `\\`, `\'`, `\NNN\`, `\xHH\`, `\uXXXX`), `0'c`
character codes, `%` and `/* */` comments. Everything it looks at is an ASCII byte.
*/

%!  max_nesting(-Depth) is det.
%
%   The deepest bracket nesting a model file may have. A saved model nests a few levels
%   (a clause, a list of labels).
max_nesting(1000).

%!  check_text(+Abs, +File) is det.
%
%   File's bytes (at the absolute path Abs) are UTF-8 and nest brackets at most
%   max_nesting/1 deep outside quotes and comments; else
%   `error(lead1_model_file(File, Line, Message), _)`. Bytes, not characters: a bad
%   UTF-8 sequence is found here rather than warned about by the reader.
check_text(Abs, File) :-
    max_nesting(Max),
    setup_call_cleanup(
        open(Abs, read, In, [type(binary)]),
        ( stream_to_lazy_list(In, Bytes),   % read as scanned: memory of a block, not the file
          catch(once(scan(Bytes, code, 1, 0, Max)), scan_error(Line, Why),
                model_error(File, Line, Why)) ),
        close(In)).

%   scan(+Bytes, +State, +Line, +Depth, +Max): State is code, quote(Q), line_comment or
%   block_comment; throws scan_error(Line, Message)
scan([], State, Line, _, _) :-
    (   State = quote(_)
    ->  throw(scan_error(Line, 'a quoted text is not closed before the end of the file'))
    ;   true
    ).
scan([B|Bs], State, Line0, D0, Max) :-
    (   B =:= 0'\n -> Line is Line0 + 1 ; Line = Line0 ),
    (   B < 0x80
    ->  Rest = Bs
    ;   utf8_tail(B, N), length(Cont, N), append(Cont, Rest, Bs),
        maplist([C]>>(C >= 0x80, C =< 0xBF), Cont)
    ->  true
    ;   throw(scan_error(Line0, 'not UTF-8 text (a model file is UTF-8)'))
    ),
    scan_byte(State, B, Rest, Rest1, Line0, D0, D, State1, Max),
    scan(Rest1, State1, Line, D, Max).

utf8_tail(B, 1) :- B >= 0xC2, B =< 0xDF, !.
utf8_tail(B, 2) :- B >= 0xE0, B =< 0xEF, !.
utf8_tail(B, 3) :- B >= 0xF0, B =< 0xF4.

%   scan_byte(+State, +Byte, +Rest0, -Rest, +Line, +Depth0, -Depth, -State, +Max)
scan_byte(code, B, Rest0, Rest, Line, D0, D, State, Max) :-
    !,
    (   open_bracket(B)
    ->  D is D0 + 1, Rest = Rest0, State = code,
        (   D > Max
        ->  format(atom(Why), 'terms nested deeper than ~d brackets', [Max]),
            throw(scan_error(Line, Why))
        ;   true
        )
    ;   close_bracket(B)
    ->  D is max(0, D0 - 1), Rest = Rest0, State = code
    ;   D = D0,
        (   quote(B)
        ->  Rest = Rest0, State = quote(B)
        ;   B =:= 0'%
        ->  Rest = Rest0, State = line_comment
        ;   B =:= 0'/, Rest0 = [0'*|Rest]
        ->  State = block_comment
        ;   B =:= 0'0, Rest0 = [0''|R1]
        ->  State = code,                   % 0'c, 0'\c, 0''' : one character
            (   R1 = [0'\\|R2]
            ->  escape(R2, Rest)
            ;   R1 = [0'', 0''|Rest] -> true
            ;   R1 = [_|Rest] -> true
            ;   Rest = R1
            )
        ;   Rest = Rest0, State = code
        )
    ).
scan_byte(quote(Q), B, Rest0, Rest, _, D, D, State, _) :-
    !,
    (   B =:= 0'\\
    ->  escape(Rest0, Rest), State = quote(Q)
    ;   B =:= Q
    ->  (   Rest0 = [Q|Rest]                % a doubled quote stands for itself
        ->  State = quote(Q)
        ;   Rest = Rest0, State = code
        )
    ;   Rest = Rest0, State = quote(Q)
    ).
scan_byte(line_comment, B, Rest, Rest, _, D, D, State, _) :-
    !,
    (   B =:= 0'\n -> State = code ; State = line_comment ).
scan_byte(block_comment, B, Rest0, Rest, _, D, D, State, _) :-
    (   B =:= 0'*, Rest0 = [0'/|Rest]
    ->  State = code
    ;   Rest = Rest0, State = block_comment
    ).

%   escape(+Bytes, -Rest): skip the escape sequence after a backslash: `\NNN\` (octal),
%   `\xHH\` (hex; the closing backslash optional, as SWI-Prolog reads them), or one
%   character (`\n`, `\\`, `\'`, `\u` and `\U`, whose hex digits are plain text)
escape([C|Cs], Rest) :-
    C >= 0'0, C =< 0'7,
    !,
    skip_digits(Cs, octal, Rest).
escape([0'x|Cs], Rest) :-
    !,
    skip_digits(Cs, hex, Rest).
escape([_|Rest], Rest) :- !.
escape([], []).

skip_digits([C|Cs], Base, Rest) :-
    digit(Base, C),
    !,
    skip_digits(Cs, Base, Rest).
skip_digits([0'\\|Rest], _, Rest) :- !.
skip_digits(Rest, _, Rest).

digit(octal, C) :- C >= 0'0, C =< 0'7.
digit(hex, C) :- ( C >= 0'0, C =< 0'9 ; C >= 0'a, C =< 0'f ; C >= 0'A, C =< 0'F ), !.

open_bracket(0'().
open_bracket(0'[).
open_bracket(0'{).
close_bracket(0')).
close_bracket(0']).
close_bracket(0'}).
quote(0'').
quote(0'").
quote(0'`).
