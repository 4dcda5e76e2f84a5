/* CSV rows of doubles in Python's repr notation, from orjson's text of the rows.
 *
 * orjson writes each double with the shortest digits that read back to it, as
 * Python's repr does, in a notation that differs from repr's in two ranges:
 *
 *   1e-5 <= |x| < 1e-4   orjson 0.0000D[DDD]   repr D[.DDD]e-05
 *   1e-9 <= |x| < 1e-5   orjson D[.DDD]e-N     repr D[.DDD]e-0N
 *
 * (elsewhere the two are the same text). rc_csv_rows rewrites orjson's text of
 * a 2-D array, [[a,b],[c,d]], as CSV rows, a,b\nc,d\n, with those two ranges
 * in repr's notation: one pass over the bytes. Text of any other form (null
 * for a non-finite value, an exponent form not listed above) is refused, and
 * the caller formats those rows itself.
 *
 * Compiled and loaded by rotorcosim/cosim/csvtext.py.
 */
#include <stdint.h>
#include <string.h>

/* Bytes that end the digits of a number: ',' and ']' end it, 'e' starts its exponent. */
static unsigned char stops[256] = {[','] = 1, [']'] = 1, ['e'] = 1};

#define ONES 0x0101010101010101ULL
#define HIGHS 0x8080808080808080ULL
/* 0x80 in the first byte of w that equals c (and possibly in later bytes) */
#define MATCH(w, c) ((((w) ^ (ONES * (c))) - ONES) & ~((w) ^ (ONES * (c))) & HIGHS)

/* Copy bytes from *pp to *po up to the first stop byte, advancing both to it. Eight
   bytes at a time while eight are left (out has room for the bytes written past the
   stop, which later writes overwrite), then byte by byte. */
static void copy_digits(const char **pp, char **po, const char *end)
{
    const char *p = *pp;
    char *o = *po;
#if defined(__GNUC__) && defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    while (end - p >= 8) {
        uint64_t w, m;
        memcpy(&w, p, 8);
        memcpy(o, &w, 8);
        m = MATCH(w, ',') | MATCH(w, ']') | MATCH(w, 'e');
        if (m) {
            int k = __builtin_ctzll(m) >> 3;
            *pp = p + k;
            *po = o + k;
            return;
        }
        p += 8;
        o += 8;
    }
#else
    (void)end;
#endif
    while (!stops[(unsigned char)*p])
        *o++ = *p++;
    *pp = p;
    *po = o;
}

/* Copy the number at *pp to *po in repr's notation, advancing both past it; 0, or -1 if
   it is not a number in the notation described above. The text ends with ']', so every
   scan stops inside it. */
static int number(const char **pp, char **po, const char *end)
{
    const char *p = *pp;
    char *o = *po, *digits;
    if (*p == '-')
        *o++ = *p++;
    if (*p < '0' || *p > '9')  /* null, NaN, nothing */
        return -1;
    digits = o;
    copy_digits(&p, &o, end);
    if (*p == 'e') {  /* D[.DDD]e-N or D[.DDD]e+NN: two exponent digits at least */
        const char *x = p++;
        if (*p != '-' && *p != '+')
            return -1;
        *o++ = 'e';
        *o++ = *p++;
        copy_digits(&p, &o, end);
        if (p - x < 3)
            return -1;
        if (p - x == 3) {  /* one digit */
            if (x[1] != '-')
                return -1;
            o[0] = o[-1];
            o[-1] = '0';
            o++;
        }
    } else if (o - digits > 6 && memcmp(digits, "0.0000", 6) == 0) {  /* 1e-5 <= |x| < 1e-4 */
        size_t rest = (size_t)(o - digits) - 7;  /* the digits after the first */
        if (digits[6] == '0')
            return -1;
        digits[0] = digits[6];
        o = digits + 1;
        if (rest) {
            *o++ = '.';
            memmove(o, digits + 7, rest);
            o += rest;
        }
        memcpy(o, "e-05", 4);
        o += 4;
    }
    if (*p != ',' && *p != ']')  /* a second exponent */
        return -1;
    *pp = p;
    *po = o;
    return 0;
}

/* Rows of in[0..n), orjson's text of a 2-D array with at least one row, written to
   out as CSV: numbers joined by ',', each row ended by '\n'. out must hold
   rc_csv_capacity(n) bytes. Returns the number of bytes written, or -1 where the text
   is not of that form (nothing useful is then in out). */
int64_t rc_csv_rows(const char *in, int64_t n, char *out)
{
    const char *p = in, *end = in + n;
    char *o = out;
    if (n < 4 || in[0] != '[' || in[1] != '[' || in[n - 1] != ']')
        return -1;
    p++;
    for (;;) {  /* a row */
        if (*p++ != '[')
            return -1;
        for (;;) {  /* a number */
            if (number(&p, &o, end) < 0)
                return -1;
            if (*p++ == ']')
                break;
            *o++ = ',';
        }
        *o++ = '\n';
        if (p + 1 < end && *p == ',') {
            p++;
            continue;
        }
        return (p + 1 == end && *p == ']') ? (int64_t)(o - out) : -1;
    }
}

/* Bytes rc_csv_rows may write for n bytes of input: a number grows by one byte at
   most (an exponent digit) and takes at least five input bytes with its separator. */
int64_t rc_csv_capacity(int64_t n) { return n + n / 4 + 16; }
